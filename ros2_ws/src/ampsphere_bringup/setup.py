"""Install ampsphere_bringup as an ament_python package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ampsphere_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description='Bring-up of the ampsphere graph and the ampsphere command-line tool.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'ampsphere = ampsphere_bringup.cli:main',
        ],
    },
)
