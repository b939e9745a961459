# A 1000 Hz servo (beyond the paper's 200 Hz), given after config/cosmos.yaml:
#   ros2 run <package> <executable> --ros-args --params-file config/cosmos.yaml \
#       --params-file config/cosmos_1khz.yaml
# A 5 ms force loop (k_f ~ 35-50 on the table: what friction coupled into the force loop
# asks for, docs/experiments.md), motion gains for omega = 50 rad/s, and the sensor's
# low-pass raised to 200 Hz, below the load cells' 250 Hz resonance.
/**:
  ros__parameters:
    servo_rate_hz: 1000.0
    force_rise_time_s: 0.005
    kp_position: 2500.0
    kv_position: 100.0
    kp_orientation: 2500.0
    kv_orientation: 100.0
    cutoff_hz: 200.0
