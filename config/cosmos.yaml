# The paper's experimental set-up (Khatib and Burdick, section 6) for the five COSMOS nodes:
#   ros2 run <package> <executable> --ros-args --params-file config/cosmos.yaml [-p name:=value]
#
# Every default lives in the node that declares the parameter (the gains and the force
# design in cosmos_control.gains); this file sets only what differs from them: the scene of
# the experiments. The bare simulator starts in free space.
#
# Only a '/**' section, so that a `-p name:=value` given after this file wins for every
# parameter: ROS 2 applies a node's overrides key by key ('/**', then the node's name) in
# the order the keys first appear, and `-p` is stored under '/**'. A section named after a
# node would win over any later `-p` (README, 'Parameters').
/**:
  ros__parameters:
    table.enabled: true           # top at z = 0.25 m, under the home tip (k_e 1e5 N/m)
    incline.enabled: true         # 20 degrees about x0
    cylinder.enabled: true        # radius 5 cm, along x0
