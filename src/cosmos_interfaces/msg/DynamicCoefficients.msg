# Configuration-dependent dynamic coefficients of eq. 10, 11, 14, computed by the high-level
# processor (dynamics node) for one configuration q, with the decoded task and the gains in
# force (section 5): everything a servo uses, and nothing else. Matrices are flattened
# row-major. Frames: R0 for J0, Lambda0, Omega, the tip pose and the task.
std_msgs/Header header        # stamp: the sim time of the joint state q was taken from
uint32 n                      # number of joints
float64[] q                   # rad, the configuration these coefficients belong to
float64[] j0                  # 6 x n basic Jacobian of eq. 12 at the contact frame, rows [v; omega]
float64[] lambda0             # 6 x 6 operational-space kinetic energy matrix (kg, kg m, kg m^2)
float64[] b_tilde             # n x n(n-1)/2, B_tilde of eq. 11 (N m s^2)
float64[] c_tilde             # n x n, C_tilde of eq. 11 (N m s^2)
float64[] g                   # n, gravity joint torques g(q) (N m)
geometry_msgs/Pose tip_pose   # contact frame pose in R0
float64[] omega               # 6 x 6 Omega of eq. 3
float64[] omega_tilde         # 6 x 6 Omega_tilde of eq. 4
uint32 task_revision          # increments each time a new specification is accepted
uint32 phase_revision         # the revision this one continues (TaskSpec.reference_stamp);
                              # its own revision when it continues none: a servo starts its
                              # contact phase, integrals and oscillation monitor afresh
                              # only when this changes
uint32 holds                  # the simulator's hold count (/safety/state 'holds') the
                              # dynamics node knew of when it computed these: a servo uses
                              # none computed before the latest hold (inputs.SafetyFollower)

# The task in force, decoded (eq. 9, 22); the whole specification is on /dynamics/task.
uint8 mode                    # TaskSpec.MODE_*
float64[] position_d          # 3, m: x_d when the specification took effect
float64[] rotation_d          # 3 x 3: its orientation (R0 <- desired frame)
float64[] twist_d             # 6, [v; omega] (m/s, rad/s): the reference moves on with it
float64 twist_duration_s      # s the twist lasts, then the reference holds (0: for ever)
builtin_interfaces/Time reference_stamp  # x_d, twist_d are the reference at this time
                              # (0: at the stamp of the first coefficients carrying it)
float64[] accel_d             # 6, xddot_d of eq. 9 (m/s^2, rad/s^2)
float64[] wrench_d            # 6, F_d of eq. 22 [f; m] (N, N m), applied to the environment

# The gains in force for this update (eq. 9, 16, 18, 22), chosen by the dynamics node (its
# parameters are the servos' gains): the task's own (use_gains), else the node's; the
# force gains K_f, K_vf designed from eq. 19-21 at THIS configuration unless fixed. 3 x 3
# matrices row-major in R0; the servos apply them along Omega_tilde only.
float64 kp_position           # 1/s^2, k_p of eq. 9, translation
float64 kv_position           # 1/s, k_v of eq. 9, translation
float64 kp_orientation        # 1/s^2, rotation
float64 kv_orientation        # 1/s, rotation
float64[] k_f                 # K_f of eq. 22, translation block (dimensionless)
float64[] k_vf                # K_vf of eq. 16, 18, 22, translation block (1/s)
float64[] k_m                 # K_f of eq. 22, rotation block (moments, dimensionless)
float64[] k_vm                # K_vf of eq. 16, 18, 22, rotation block (1/s)
float64 k_fdot                # s, force-rate feedback (after eq. 18), translation
float64 k_mdot                # s, moment-rate feedback, rotation
float64 ki_position           # 1/s, integral rate of the motion error in contact, translation
float64 ki_orientation        # 1/s, the same for rotation (not in the paper; integral.py)
float64 k_if                  # 1/s, integral rate of the force error in contact
float64 k_im                  # 1/s, integral rate of the moment error in contact

# How K_f and K_vf were obtained, and the design of eq. 19-21 behind them (designed only).
uint8 FORCE_GAINS_FIXED=0     # the task's gains or the node's k_f, k_vf
uint8 FORCE_GAINS_DESIGNED=1  # eq. 19-21 along each force axis of R_f
uint8 force_gains
float64[] m_effective         # kg, 1 / (u^T Lambda0^-1 u) along x_f, y_f, z_f (0: motion axis)
float64 k_zf                  # N/m, (1/k_s + 1/k_e)^-1 of eq. 20
float64 omega_n               # rad/s, the designed loop's natural frequency (eq. 19 + 21)
float64 zeta                  # the designed loop's damping ratio

# A redundant arm (n > 6; both empty for n <= 6, where the null space is {0}): the
# dynamically consistent null space of Khatib (1987), Gamma = J0^T F + N^T Gamma_0, for the
# posture servo (cosmos_control.nullspace), computed at the configuration q as eq. 11's
# coefficients are.
float64[] null_space_t        # n x n N^T = I - J0^T Jbar^T, Jbar = M^-1 J0^T Lambda0
float64[] mass_matrix         # n x n joint-space kinetic energy matrix M(q) (kg m^2)
