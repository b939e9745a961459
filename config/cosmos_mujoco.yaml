# The PUMA 560 with its motors: the MuJoCo plant with the reflected rotor inertias of
# urdf/puma560.yaml (rotor_inertia) as joint armature, and the same inertias in every
# controller model. Given after config/cosmos.yaml (and config/cosmos_1khz.yaml, if used):
#   ros2 run <package> <executable> --ros-args --params-file config/cosmos.yaml \
#       --params-file config/cosmos_mujoco.yaml
/**:
  ros__parameters:
    rotor_inertia: true
    backend: mujoco
