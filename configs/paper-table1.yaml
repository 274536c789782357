# Table 1 of the paper (section 5): the 16-link simulation of worm-like locomotion whose joint
# torques are Fig. 5. A study model, not the FUM Snake-3: uniform slender rods, no servos.
robot:
  name: paper Table 1
  links: 16
  link_length: 0.1            # m, l
  link_mass: 0.1              # kg, m
gait:
  alpha: 0.5235987755982988   # rad, pi/6 (initial winding angle)
  kn: 2.0                     # K_n
  body_length: 1.6            # m, L = n l
  profile: paper              # eq. 49: s-ddot = a, 0, -a over [0, T/10), [T/10, 9T/10), [9T/10, T)
  duration: 20.0              # s, T
  accel: 0.0625               # m/s^2, a
contact:
  mu: 0.3                     # coefficient of dynamic friction
  gravity: 9.81
  support_rule: outermost     # the paper's model: the two outermost supports carry the body
limits:
  joint_range_deg: 125
  max_joint_speed_dps: 360
  # The paper's study has no servo behind it. Its gait needs about 2.96 N·m (our joint 7, near
  # the CoM, at t = 18.8 s in the braking phase of eq. 49; 2.25 N·m with
  # contact.support_rule=minimum-norm), twice the AX-12's 1.5 N·m: with 1.5 the planner refuses it
  # (try --set limits.max_torque_nm=1.5). 3.5 N·m lets the study be planned and plotted.
  max_torque_nm: 3.5
