from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'shepherd_evolution'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # An empty glob installs nothing; the entries stay valid before the files exist.
        (os.path.join('share', package_name, 'config'),
         sorted(glob('config/*.yaml') + glob('config/*.json'))),
        (os.path.join('share', package_name, 'launch'), sorted(glob('launch/*launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='shepherd developers',
    maintainer_email='shepherd-dev@example.com',
    description=(
        'CMA-ES evolution of shepherd controllers, the evolution node and the shepherd '
        'command-line interface.'
    ),
    license='Apache-2.0',
    extras_require={
        'test': [
            'pytest',
        ],
    },
    entry_points={
        'console_scripts': [
            'evolution_node = shepherd_evolution.evolution_node:main',
            'shepherd = shepherd_evolution.cli:main',
        ],
    },
)
