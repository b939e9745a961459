from setuptools import find_packages, setup

package_name = 'cosmos_benchmark'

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
    description='The benchmark: library costs, the graph in lockstep and real time, and the '
                'bare rclpy limit.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': ['benchmark = cosmos_benchmark.benchmark:main']},
)
