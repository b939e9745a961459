# Servo gains of eq. 9 and eq. 22 at the level of the decoupled unit-mass end effector.
float64 kp_position   # 1/s^2, k_p for translation (eq. 9)
float64 kv_position   # 1/s,   k_v for translation (eq. 9)
float64 kp_orientation  # 1/s^2
float64 kv_orientation  # 1/s
float64 k_f           # force error gain K_f (eq. 22), dimensionless
float64 k_vf          # velocity damping K_vf along force directions (eq. 22), 1/s
float64 k_m           # moment error gain (rotation block of eq. 22), dimensionless
float64 k_vm          # angular velocity damping along moment directions, 1/s
# Integral rates in contact (not in the paper; cosmos_control.integral), 1/s, 0: none.
float64 ki_position   # motion error along Omega, translation (eq. 9 as a PID)
float64 ki_orientation  # orientation error along Omega, rotation
float64 k_if          # force error along Omega_tilde (eq. 22 as a PI), below k_vf
float64 k_im          # moment error along Omega_tilde, below k_vm
