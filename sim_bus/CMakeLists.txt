# sim_bus/: simulated AX-12 chain, in-process port and the dxl-sim daemon (target snake3_sim_bus).
