"""
puma_sim: the simulated PUMA 560 (PyBullet) that stands in for the paper's plant.

`puma_sim.simulation` is plain Python (numpy + pybullet, no rclpy);
`puma_sim.puma_sim_node` wraps it as a ROS 2 node.
"""
