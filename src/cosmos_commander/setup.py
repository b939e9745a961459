from setuptools import find_packages, setup

package_name = 'cosmos_commander'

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
    description='The client API of the COSMOS graph: task specifications, an observer, '
                'the task_spec command.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'task_spec = cosmos_commander.task_cli:main',
        'watch = cosmos_commander.watch:main',
    ]},
)
