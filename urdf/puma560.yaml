# The PUMA 560 of Khatib and Burdick's experiments: what its URDF (puma560.urdf) cannot say.
# Joint names, limits (position, velocity, effort), masses and inertias are the URDF's; the
# values and their published sources are in docs/robot.md.
urdf: puma560.urdf
# rad, joints 1-6: the finger pointing down, its tip 5 cm over the table of config/cosmos.yaml
home_q: [0.0, 0.5301, -3.2017, 0.0, -0.47, 3.141592653589793]
# The finger force sensor (section 6): three prismatic load cells, locked in the controller's
# model (it treats the finger as rigid), sprung in the simulator.
load_cell_joints: [finger_load_cell_x, finger_load_cell_y, finger_load_cell_z]
finger_stiffness: 5.0e4       # N/m, k_s of each load cell (the paper gives none: 0.2 mm at 10 N)
contact_frame: finger_contact  # the operational point: the far point of the finger-tip sphere
sensor_frames:                 # frame of each sensor's raw reading
  finger: finger
  wrist: wrist_ft_sensor
# Range of each sensor's raw reading, per component: force N, moment N m. A reading beyond it
# is a bad sample at every reader. The finger's load cells cannot read more than k_s times
# their travel (5.0e4 N/m x 5 mm = 250 N, the URDF's joint limits); 200 N is their range.
sensor_range:
  finger: {force: 200.0, moment: 0.0}
  wrist: {force: 200.0, moment: 20.0}
# Joint friction, joint side (Armstrong, Khatib and Burdick 1986, as Corke tabulates them).
friction:
  breakaway: [6.3, 5.5, 2.6, 1.3, 1.0, 1.2]                   # N m, static
  coulomb_positive: [24.7, 13.6, 7.09, 0.85, 0.67, 0.30]      # N m, for qd > 0
  coulomb_negative: [27.2, 7.65, 5.64, 1.29, 1.04, 0.81]      # N m (magnitude), for qd < 0
  viscous: [5.80, 9.50, 3.98, 0.41, 0.43, 0.22]               # N m s/rad
# Reflected rotor inertia Jm G^2 of each joint's motor, joint side, kg m^2 (Armstrong, Khatib
# and Burdick 1986, as Corke tabulates them): joint armature in a plant that models it (the
# MuJoCo backend) and then in the controller's model too (parameter rotor_inertia).
rotor_inertia: [0.784, 2.325, 0.577, 0.191, 0.171, 0.194]
