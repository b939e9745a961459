"""
puma_sim: the simulated PUMA 560 (PyBullet) that stands in for the paper's plant.

`puma_sim.config` holds the simulation's settings (SimulationConfig, ObjectSpec,
default_environment), `puma_sim.simulation` the plant (PumaSimulation), both plain Python
(numpy + pybullet, no rclpy); `puma_sim.drive` is the drive's safety rule (Drive: safe
hold, torque guard, contribution and reset rules; numpy + cosmos_control.safety, no
rclpy); `puma_sim.puma_sim_node` wraps them as a ROS 2 node. The robot's facts come from
the robot description (cosmos_description.load_robot).
"""
