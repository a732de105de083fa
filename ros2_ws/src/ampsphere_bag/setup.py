"""Install ampsphere_bag as an ament_python package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ampsphere_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description='Record, play, inspect, recover and analyse MCAP bags in the rosbag2 layout.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'record = ampsphere_bag.cli:record_entry',
            'play = ampsphere_bag.cli:play_entry',
        ],
    },
)
