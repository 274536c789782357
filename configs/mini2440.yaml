# FUM Snake-3 on its Mini2440 board: configs/fum-snake3.yaml with the bus at a rate the board's
# UART makes. The init script (firmware/deploy/S90snake3) runs this profile; the deploy bundle
# ships it as etc/snake3/mini2440.yaml. Robot, gait and limits are those of fum-snake3.yaml.
#
# The rate. The S3C2440's UART divides its clock by 16 x (UBRDIV + 1), UBRDIV an integer; the
# Mini2440 runs PCLK at 50 MHz (FCLK 400 MHz, HCLK 100 MHz), so the UART makes
# 3 125 000 / (UBRDIV + 1) bps. The AX-12 makes 2 000 000 / (n + 1) bps (its Baud Rate register
# n). 1 000 000 bps (n = 1) gives 3.125 -> UBRDIV 2 -> 1 041 667 bps, +4.2 %: more than a UART
# peer tolerates. The fastest AX-12 rate within 2 % from PCLK:
#   n = 6: 2 000 000 / 7 = 285 714 bps; 3 125 000 / 285 714 = 10.94 -> UBRDIV + 1 = 11
#   -> 284 091 bps, -0.57 %.
# (500 000, 400 000, 250 000 and 200 000 bps are +4.2 %, -2.3 %, +4.2 % and -2.3 % off; 125 000
# bps, n = 15, UBRDIV + 1 = 25, is exact but half as fast.) Another UART clock, FCLK/n, is in
# docs/serial-ports.md. A factory chain (1 000 000 bps) is moved to this rate once, over a link
# that makes 1 Mbps (a USB adapter, or this UART with the FCLK/n clock):
#   snake3 set-baud --config mini2440.yaml --port /dev/ttyUSB0 --baud 1000000 --to 285714
robot:
  name: FUM Snake-3
  links: 9
  link_length: 0.0744444444   # m: 670 mm fully flat / 9 links
  link_mass: 0.155555556      # kg: 1.4 kg with motors and electronics / 9 links
  com_offset: null            # m from the rear joint; null = half the link (uniform rod)
  inertia: null               # kg m^2; null = m l^2 / 12 (uniform slender rod)
  width: 0.075                # m
  height: 0.060               # m
  joint_axis_height: 0.030    # m above the link's bottom
  link_end: rounded           # the curvilinear Plexiglas sidewalls (section 6.1)
# The gait, chosen with the planner (`snake3 plan --config configs/fum-snake3.yaml`, scanning
# --set gait.alpha=0.3..0.7 and gait.wave_speed=0.03..0.1). The binding limit is the torque and
# it is mostly gravity: the middle joints (4, 5) carry half the body while it is lifted, about
# 1.03-1.12 N·m for every alpha in 0.3..0.6 rad, a little less for a more arched body and a
# little more for a faster wave. alpha = 0.6 rad travels 2.6x further a wave than 0.3 rad and
# keeps 18 deg of joint travel in reserve (peak |phi| 44 of 62.5 deg); 0.05 m/s keeps joint
# speeds near 40 deg/s (of 360) and the peak torque at 1.03 N·m, a 31 % margin to the AX-12's
# 1.5 N·m stall torque (which it cannot hold for long anyway).
gait:
  kn: 2.0                     # two waves: at least two supports at every instant (section 6.2)
  alpha: 0.6                  # rad (see above)
  body_length: null           # m; null = 9 x link_length = 0.67 m
  profile: continuous
  duration: 0.0               # s; 0 = run until stopped (SIGINT ramps the amplitude down)
  wave_speed: 0.05            # m/s, head first
  ramp: 2.0                   # s, amplitude ramp at start and stop
  accel: 0.0625               # m/s^2 (unused by the continuous profile)
contact:
  mu: 0.3
  gravity: 9.81
  # The load split when three or more points touch (statically indeterminate). The paper's rule
  # (outermost: only the two end supports carry it) makes a robot lying straight on the floor
  # bridge its whole length between its two tips: 1.14 N·m at the middle joints at t = 0, a load
  # the real robot never feels. minimum-norm spreads the load over every touching point.
  support_rule: minimum-norm
  touch_tolerance: 0.001      # m
limits:
  joint_range_deg: 125        # 125 deg between adjacent links = +-62.5 deg about straight
  max_joint_speed_dps: 360    # AX-12 at no load
  max_torque_nm: 1.5          # AX-12 stall torque
  torque_margin: 0.0
  check_stability: true
servos:                       # joint 1 (between link 1 = head and link 2) first
  - {id: 1, offset: 0, direction: 1}
  - {id: 2, offset: 0, direction: 1}
  - {id: 3, offset: 0, direction: 1}
  - {id: 4, offset: 0, direction: 1}
  - {id: 5, offset: 0, direction: 1}
  - {id: 6, offset: 0, direction: 1}
  - {id: 7, offset: 0, direction: 1}
  - {id: 8, offset: 0, direction: 1}
bus:
  baud: 285714                # bps (AX-12 register 6); the S3C2440 makes 284 091 (above)
  return_delay_us: 0
  reply_margin_us: 200
  echo: false
  direction_pin: none
  retries: 2
loop:
  rate_hz: 100
  on_fault: hold
  missed_deadline_budget: 10
  overload_time_s: 0.5
  approach_speed_dps: 30
  feedback: full
sim:
  backend: simple
  seed: 1
# The crossing the loop runs over a terrain (docs/terrain.md): the head's travel per wave cycle
# while it crosses, calibrated on the physics body's crossing of a 0.15 m gap (the "physics:
# stride" line of `snake3 run --config configs/fum-snake3.yaml --sim --set sim.backend=physics
# --set 'terrain=[{gap: {at: 0.05, width: 0.15}}]' --set crossing.stride=null --duration 30`:
# 13.4 mm/s x the 6.7 s wave period). The flat floor's is 0.111 m: the held section slows it.
crossing:
  stride: 0.0898              # m per wave cycle at full amplitude
  tolerance: 0.05             # the estimate may be this far off (fraction of the travel)
  margin: 0.03                # m held beyond the tolerance before and after a feature
  ramp: 1.0                   # s, each joint's blend into and out of its hold
