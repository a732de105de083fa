"""Install ampsphere_view as an ament_python package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ampsphere_view'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/layouts', glob('layouts/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description='Foxglove view of the graph and of bags, and the onboard camera.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'view = ampsphere_view.view_node:main',
            'camera = ampsphere_view.camera_node:main',
        ],
    },
)
