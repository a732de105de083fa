"""Test helper: call std_srvs/Trigger services of a node in order, print one JSON line each.

``bag_call.py NODE SERVICE [SERVICE ...]`` calls ``NODE/SERVICE`` for each (waiting up to
``--timeout`` s for each service to appear) and prints
``{"service": ..., "success": ..., "message": ...}``.
"""

import argparse
import json
import sys

import rclpy
from rclpy.utilities import remove_ros_args
from std_srvs.srv import Trigger


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('node')
    parser.add_argument('services', nargs='+')
    parser.add_argument('--timeout', type=float, default=20.0)
    args = parser.parse_args(remove_ros_args(sys.argv)[1:])
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('bag_call', start_parameter_services=False)
    code = 0
    try:
        for name in args.services:
            client = node.create_client(Trigger, f'{args.node.rstrip("/")}/{name}')
            if not client.wait_for_service(timeout_sec=args.timeout):
                print(json.dumps({'service': name, 'error': 'not available'}), flush=True)
                code = 1
                break
            future = client.call_async(Trigger.Request())
            rclpy.spin_until_future_complete(node, future, timeout_sec=args.timeout)
            result = future.result()
            if result is None:
                print(json.dumps({'service': name, 'error': 'no response'}), flush=True)
                code = 1
                break
            print(json.dumps({'service': name, 'success': result.success,
                              'message': result.message}), flush=True)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
