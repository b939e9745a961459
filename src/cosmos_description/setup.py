import os

from setuptools import find_packages, setup

package_name = 'cosmos_description'
here = os.path.dirname(os.path.abspath(__file__))


def urdf_files():
    """Return the files of urdf/ (a symlink to the top-level urdf/ directory)."""
    root = os.path.join(here, 'urdf')
    return sorted(os.path.join('urdf', f) for f in os.listdir(root)
                  if not f.startswith('.') and os.path.isfile(os.path.join(root, f)))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/urdf', urdf_files()),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='COSMOS maintainers',
    maintainer_email='maintainers@cosmos-control.org',
    description='The robot: its URDF and what the URDF cannot say (home pose, sensor joints '
                'and frames, friction), the one place every layer asks for them.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': []},
)
