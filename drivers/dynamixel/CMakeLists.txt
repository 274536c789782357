# drivers/dynamixel: Dynamixel Protocol 1.0 codec, AX-12 control table, bus master (target snake3_dynamixel).
