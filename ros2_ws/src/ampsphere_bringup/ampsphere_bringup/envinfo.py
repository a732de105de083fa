"""``ampsphere env``: print the environment every project process runs in."""

import argparse
import os

SHOWN = ('ROS_DISTRO', 'RMW_IMPLEMENTATION', 'ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
         'ROS_STATIC_PEERS', 'FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE',
         'AMPSPHERE_ROOT', 'VIRTUAL_ENV', 'AMENT_PREFIX_PATH',
         'CMAKE_PREFIX_PATH')


def main(argv=None, prog='ampsphere env'):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.parse_args(argv)
    for name in SHOWN:
        print(f'{name}={os.environ.get(name, "")}')
    return 0
