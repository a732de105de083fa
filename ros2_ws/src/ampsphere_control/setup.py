"""Install ampsphere_control as an ament_python package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ampsphere_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/missions', glob('missions/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description=('RF receiver and ESC emulator, roll and spin PID nodes, '
                 'and the pilot transmitter (teleop).'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'receiver = ampsphere_control.receiver_node:main',
            'roll_pid = ampsphere_control.roll_pid_node:main',
            'spin_pid = ampsphere_control.spin_pid_node:main',
            'teleop = ampsphere_control.teleop_node:main',
        ],
    },
)
