"""Install ampsphere_ros (the node packages' shared ROS glue) as an ament_python package."""
from setuptools import find_packages, setup

package_name = 'ampsphere_ros'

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
    maintainer='ampsphere developers',
    maintainer_email='dev@ampsphere.invalid',
    description='ROS glue shared by the ampsphere node packages.',
    license='Apache-2.0',
)
