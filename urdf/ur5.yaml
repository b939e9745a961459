# The Universal Robots UR5 (6 joints) with the PUMA's tool: what its URDF (ur5.urdf, generated
# from example-robot-data by `python -m cosmos_description.generate`) cannot say. Joint names,
# limits (position, velocity, effort), masses and inertias are the URDF's; docs/robots.md.
urdf: ur5.urdf
# rad, shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3: elbow up, wrist down,
# the finger pointing straight down (finger x along x0, z along -z0, the PUMA's home
# orientation), its contact point at (0.550, -0.150, 0.300) m in R0 (base_link), 5 cm over
# the table of config/cosmos.yaml: the PUMA's home point. Solved by inverse kinematics in the
# generator (it prints it), rounded to 4 decimals.
home_q: [-0.4589, -1.3984, 1.3616, -1.5340, -1.5708, -2.0297]
# The finger force sensor, as on the PUMA (puma560.yaml): the same tool, the same joints.
load_cell_joints: [finger_load_cell_x, finger_load_cell_y, finger_load_cell_z]
finger_stiffness: 5.0e4       # N/m, k_s of each load cell
contact_frame: finger_contact  # the operational point: the far point of the finger-tip sphere
sensor_frames:                 # frame of each sensor's raw reading
  finger: finger
  wrist: wrist_ft_sensor
sensor_range:                  # N, N m per component: the PUMA's (the same sensors)
  finger: {force: 200.0, moment: 0.0}
  wrist: {force: 200.0, moment: 20.0}
# Joint friction: none. No friction model of this arm is shipped (example-robot-data's UR5
# states damping 0 and friction 0), and none is invented here: run without joint friction.
friction:
  breakaway: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]         # N m
  coulomb_positive: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # N m
  coulomb_negative: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # N m
  viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]           # N m s/rad
# Reflected rotor inertia: none shipped (the URDF has none, and no values are invented):
# zeros, the bare linkage.
rotor_inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
