# COSMOS graph parameters (Khatib and Burdick, section 5); one file for all five nodes:
#   ros2 run <package> <executable> --ros-args --params-file config/cosmos.yaml
# Units SI. Frames: R0 = base_link (mounting surface, z up).

/**:
  ros__parameters:
    # Rates every node must agree on. servo_rate_hz is the control tick (servos and the
    # simulator's control period); servo_rate_hz / dynamics_rate_hz must be a whole number.
    servo_rate_hz: 200.0        # COSMOS low-level servos, 200 Hz
    dynamics_rate_hz: 100.0     # COSMOS high-level dynamics, 100 Hz
    lockstep: true              # the simulator waits for every torque contribution of a tick
    # SCHED_FIFO priority of each process (0: the normal scheduler). Needs CAP_SYS_NICE (or
    # an RLIMIT_RTPRIO); without it a node warns and runs normally. README 'Performance'.
    realtime_priority: 0

puma_sim:
  ros__parameters:
    gui: false
    physics_dt: 0.0005          # s; the servo period must be a whole number of steps
    initial_q: [0.0, 0.5301, -3.2017, 0.0, -0.47, 3.141592653589793]  # tip 5 cm over the table
    contributions: ['/position_servo/torque', '/orientation_servo/torque']
    lockstep_timeout_s: 2.0     # wall time without a complete tick before a fault
    resend_period_s: 0.02       # wall time after which an unanswered tick is sent again
    joint_friction: false       # Coulomb + viscous + static breakaway (PUMA560.md)
    finger_stiffness: 50000.0   # k_s of each load cell, N/m
    # Environment (contact stiffness k_e N/m, damping N s/m, Coulomb friction coefficient).
    table.enabled: true
    table.center: [0.55, -0.15, 0.125]
    table.size: [0.4, 0.4, 0.25]          # top at z = 0.25 m, under the home tip
    table.rpy: [0.0, 0.0, 0.0]
    table.stiffness: 100000.0
    table.damping: 500.0
    table.friction: 0.3
    incline.enabled: true
    incline.center: [0.55, 0.3, 0.15]
    incline.size: [0.3, 0.3, 0.1]
    incline.rpy: [0.3490658503988659, 0.0, 0.0]   # 20 degrees about x0
    incline.stiffness: 100000.0
    incline.damping: 500.0
    incline.friction: 0.3
    cylinder.enabled: true
    cylinder.center: [0.55, -0.55, 0.2]
    cylinder.axis: [1.0, 0.0, 0.0]
    cylinder.radius: 0.05
    cylinder.length: 0.3
    cylinder.stiffness: 100000.0
    cylinder.damping: 500.0
    cylinder.friction: 0.3

dynamics:
  ros__parameters:
    contact_frame: finger_contact

position_servo:
  ros__parameters:
    kp_position: 400.0
    kv_position: 40.0
    k_f: 1.0
    k_vf: 60.0
    k_fdot: 0.0
    transition_duration_s: 0.05
    contact_threshold_n: 1.0

orientation_servo:
  ros__parameters:
    kp_orientation: 400.0
    kv_orientation: 40.0
    k_m: 1.0
    k_vm: 40.0
    k_mdot: 0.0
    transition_duration_s: 0.05
    contact_threshold_n: 1.0

force_sensor:
  ros__parameters:
    source: finger
    cutoff_hz: 60.0
    rate_cutoff_hz: 30.0
    tare_samples: 20
