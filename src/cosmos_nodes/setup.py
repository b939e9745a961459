from setuptools import find_packages, setup

package_name = 'cosmos_nodes'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='COSMOS ROS 2 maintainers',
    maintainer_email='maintainers@cosmos-control.org',
    description='COSMOS processor roles as rclpy nodes.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'dynamics = cosmos_nodes.dynamics_node:main',
            'position_servo = cosmos_nodes.servo_node:main_position',
            'orientation_servo = cosmos_nodes.servo_node:main_orientation',
            'force_sensor = cosmos_nodes.force_sensor_node:main',
            'posture_servo = cosmos_nodes.posture_servo_node:main',
            'task_commander = cosmos_nodes.commander_node:main',
        ],
    },
)
