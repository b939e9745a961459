# Configuration-dependent dynamic coefficients of eq. 10, 11, 14, computed by the high-level
# processor (dynamics node) for one configuration q, plus the decoded task (section 5).
# Matrices are flattened row-major. Frames: R0 for J0, Lambda0, Omega, the tip pose.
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
TaskSpec task                 # the task specification in force (already validated)
uint32 task_revision          # increments each time a new specification is accepted
