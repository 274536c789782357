# FUM Snake-3: gait tuned by snake3 tune (docs/tuner.md), objective speed.
# Made by: snake3 tune --config configs/fum-snake3.yaml --set limits.torque_margin=0.2 --objective speed --evals 1200 --jobs 2 --seed 1 --out configs/fum-snake3-tuned.yaml --csv build/tune-fum.csv --plot docs/physics/tune.png
# Achieved on the physics body (20 s run): steady speed 162.4 mm/s head first (CoM x travel over gait time 3.00..18.00 s),
# cost of transport 1.743; wave period 0.980 s. Peak measured servo load 1.199 N·m (joint 3) of 1.200 usable;
# margins: joint range 7.5 deg, joint speed 7.6 deg/s, planned torque 0.138 N·m, measured load 0.001 N·m, stability 25.7 mm.
# The configuration's own gait made 16.5 mm/s under the same rule.
# Reproduce: snake3 run --config configs/fum-snake3-tuned.yaml --sim --set sim.backend=physics --duration 20
robot:
  name: FUM Snake-3
  links: 9
  link_length: 0.0744444444
  link_mass: 0.155555556
  com_offset: 0.0372222222
  inertia: 7.184042078705992e-05
  width: 0.075
  height: 0.06
  joint_axis_height: 0.03
  link_end: rounded
gait:
  alpha: 0.7663349543635035  # rad, tuned (was 0.6)
  kn: 1.938553578831259  # tuned (was 2)
  body_length: 0.6699999995999999
  profile: continuous
  duration: 0.0
  wave_speed: 0.35252089036421863  # m/s, tuned (was 0.05)
  ramp: 2.0
  accel: 0.0625
contact:
  mu: 0.3
  gravity: 9.81
  support_rule: minimum-norm
  touch_tolerance: 0.001
limits:
  joint_range_deg: 125.0
  max_joint_speed_dps: 360.0
  max_torque_nm: 1.5
  torque_margin: 0.2
  check_stability: true
servos:
  - {id: 1, offset: 0, direction: 1}
  - {id: 2, offset: 0, direction: 1}
  - {id: 3, offset: 0, direction: 1}
  - {id: 4, offset: 0, direction: 1}
  - {id: 5, offset: 0, direction: 1}
  - {id: 6, offset: 0, direction: 1}
  - {id: 7, offset: 0, direction: 1}
  - {id: 8, offset: 0, direction: 1}
bus:
  baud: 1000000
  return_delay_us: 0
  reply_margin_us: 200
  echo: false
  direction_pin: none
  retries: 2
loop:
  rate_hz: 100.0
  on_fault: hold
  missed_deadline_budget: 10
  overload_time_s: 0.5
  approach_speed_dps: 30.0
  feedback: full
  max_tracking_error_deg: 15.0
  tracking_fault_s: 0.2
sim:
  backend: simple
  seed: 1
tune:
  duration: 20.0
  settle: 1.0
http:
  stream_hz: 25.0
