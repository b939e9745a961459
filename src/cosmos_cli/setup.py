from setuptools import find_packages, setup

package_name = 'cosmos_cli'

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
    maintainer='COSMOS maintainers',
    maintainer_email='maintainers@cosmos-control.org',
    description='A ros2 command: ros2cli when importable, else a stand-in for ros2 run.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            # No script_dir redirect in setup.cfg: `ros2` lands in <prefix>/bin, which
            # install/setup.bash puts on PATH.
            'ros2 = cosmos_cli.main:main',
        ],
    },
)
