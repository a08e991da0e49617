from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'shepherd_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['presets/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # An empty glob installs nothing; the entries stay valid before the files exist.
        (os.path.join('share', package_name, 'config'), sorted(glob('config/*.yaml'))),
        (os.path.join('share', package_name, 'launch'), sorted(glob('launch/*launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='shepherd developers',
    maintainer_email='shepherd-dev@example.com',
    description=(
        'Computation- and memory-free shepherd controller (reading to constant wheel '
        'speeds) and its ROS 2 nodes.'
    ),
    license='Apache-2.0',
    extras_require={
        'test': [
            'pytest',
        ],
    },
    entry_points={
        'console_scripts': [
            'controller_node = shepherd_controller.controller_node:main',
            'controller_container = shepherd_controller.controller_container:main',
            'line_of_sight_node = shepherd_controller.line_of_sight_node:main',
        ],
    },
)
