# Task specification of Khatib & Burdick, section 2 (eq. 1-4), as published by users.
# Frames: every vector and orientation is in the base frame R0 (base_link: mounting surface,
# z up). Units: SI (m, rad, N, N m, s).
#
# Sign of forces: wrench_d is the wrench the finger tip APPLIES TO THE ENVIRONMENT
# (pressing down on a table with the finger is f_d = (0, 0, -10) N: a push along -z0).

uint8 MODE_FREE_MOTION=0        # pure motion control, Omega = I (eq. 9, 14)
uint8 MODE_IMPACT_TRANSITION=1  # eq. 18: pure dissipation along the force directions
uint8 MODE_CONTACT=2            # eq. 17 with eq. 22 active force control

std_msgs/Header header          # stamp: when the specification was issued
uint8 mode

# Force frame R_f: its orientation in R0 (columns of R(force_frame) are x_f, y_f, z_f in R0).
# S_f of eq. 3 is R(force_frame)^T. sigma_f[i] = 1: free motion along axis i of R_f;
# 0: force control along it (eq. 1, 2).
geometry_msgs/Quaternion force_frame
uint8[3] sigma_f

# Moment frame R_r and flags sigma_r, the same for rotations and moments.
geometry_msgs/Quaternion moment_frame
uint8[3] sigma_r

# Desired finger-tip (contact frame) motion in R0: x_d, xdot_d, xddot_d of eq. 9.
# pose_d is the desired pose when the specification takes effect; it then moves on with
# the constant twist_d (a straight line / fixed-axis rotation; zero twist holds the pose),
# for twist_duration_s when that is > 0.
geometry_msgs/Pose pose_d
geometry_msgs/Twist twist_d
geometry_msgs/Accel accel_d
float64 twist_duration_s        # s: pose_d moves with twist_d this long, then holds (0: always)

# A moving reference streamed by a commander (cosmos_nodes.commander_node). 0: pose_d is the
# desired pose when the specification takes effect. Otherwise pose_d and twist_d are the
# reference at this time (the graph's clock), from which it moves on with twist_d; and a
# specification that changes only the motion reference of the one in force (pose_d,
# twist_d, accel_d, twist_duration_s, this stamp) continues it: the servos' contact phase,
# integrals and oscillation monitor go on (cosmos_control.continues_task).
builtin_interfaces/Time reference_stamp

# Desired contact wrench F_d of eq. 22 in R0 (only its part along Omega_tilde acts).
geometry_msgs/Wrench wrench_d

# Optional gains; when use_gains is false the dynamics node's gains apply (its parameters,
# with the force gains designed from eq. 19-21 unless it is set to fixed gains).
bool use_gains
Gains gains

# The force-loop design of eq. 19-21 for this task (only with use_gains false; 0: the
# dynamics node's parameter). A task that sets either gets designed force gains.
float64 environment_stiffness  # k_e along the force directions, N/m (eq. 20)
float64 force_rise_time_s      # 10-90 % rise time of the designed force loop, s
