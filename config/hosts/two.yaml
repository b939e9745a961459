# A split over two hosts for `scripts/bringup --hosts config/hosts/two.yaml` (docs/hosts.md):
# the arm and its servos on one computer (the tick's loop never leaves it), the model and
# the user-level program on another.
hosts:
  arm: [puma_sim, force_sensor, position_servo, orientation_servo, posture_servo]
  brain: [dynamics, task_commander]
