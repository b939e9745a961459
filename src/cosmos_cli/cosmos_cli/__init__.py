"""A `ros2` command for workspaces built on the PyPI ROS 2 wheels (no ros2cli there)."""
