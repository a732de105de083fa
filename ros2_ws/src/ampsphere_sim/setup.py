"""Install ampsphere_sim as an ament_python package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ampsphere_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'ampsphere_sim.model': ['defaults.yaml'],
                  'ampsphere_sim': ['worlds/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/worlds', glob('ampsphere_sim/worlds/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description=('Physics model of the amphibious spherical robot (pure Python core) '
                 'and its dynamics node.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'dynamics = ampsphere_sim.dynamics_node:main',
            'fleet = ampsphere_sim.fleet_node:main',
            'simulate = ampsphere_sim.headless:main',
        ],
    },
)
