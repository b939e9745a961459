import os

from setuptools import find_packages, setup

package_name = 'cosmos_bringup'
here = os.path.dirname(os.path.abspath(__file__))


def tree(src, dest, suffixes=None):
    """
    Return data_files entries installing the files below `src` into `dest`.

    `src` is relative to this file (config is a symlink to the top-level directory). With
    `suffixes`, only files ending so are installed. A missing or empty directory gives no
    entries. Sub-directories are kept.
    """
    entries = []
    for dirpath, dirnames, filenames in os.walk(os.path.join(here, src), followlinks=True):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        files = sorted(
            os.path.relpath(os.path.join(dirpath, f), here)
            for f in filenames
            if not f.startswith('.') and (suffixes is None or f.endswith(suffixes))
            # A file removed from the source leaves a dangling symlink in the build
            # directory of a --symlink-install build: skip it.
            and os.path.isfile(os.path.join(dirpath, f)))
        if files:
            rel = os.path.relpath(dirpath, os.path.join(here, src))
            entries.append((os.path.normpath(os.path.join(dest, rel)), files))
    return entries


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ]
    + tree('config', 'share/' + package_name + '/config', suffixes=('.yaml', '.yml', '.xml')),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='COSMOS maintainers',
    maintainer_email='maintainers@cosmos-control.org',
    description='Starts the COSMOS graph: the bringup command, config/, whole-graph tests.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'bringup = cosmos_bringup.graph:main',
            'container = cosmos_bringup.container:main',
        ],
    },
)
