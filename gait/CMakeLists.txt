# gait/: serpenoid gait, kinematics, Lagrange dynamics, limit checks (target snake3_gait; Eigen only).
