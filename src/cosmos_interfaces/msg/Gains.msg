# Servo gains of eq. 9 and eq. 22 at the level of the decoupled unit-mass end effector.
float64 kp_position   # 1/s^2, k_p for translation (eq. 9)
float64 kv_position   # 1/s,   k_v for translation (eq. 9)
float64 kp_orientation  # 1/s^2
float64 kv_orientation  # 1/s
float64 k_f           # force error gain K_f (eq. 22), dimensionless
float64 k_vf          # velocity damping K_vf along force directions (eq. 22), 1/s
float64 k_m           # moment error gain (rotation block of eq. 22), dimensionless
float64 k_vm          # angular velocity damping along moment directions, 1/s
