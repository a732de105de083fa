"""Session-wide isolation for every test of the project (tests/ and the packages' test/).

Before any test runs, this claims a ROS_DOMAIN_ID that no other test run on this machine holds
(an flock on a file per domain id, held for the whole session) and forces
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so that parallel runs never see each other and no DDS
traffic leaves loopback. Every process a test spawns inherits this environment.
"""

import fcntl
import os
import random
import tempfile

# ROS_DOMAIN_IDs that are safe on Linux with the default port mapping are 0-101; 0 is where
# users' own graphs usually live, so tests take one of 1-101.
_DOMAIN_RANGE = range(1, 102)
_held_lock = None


def _claim_domain_id():
    global _held_lock
    lock_dir = os.path.join(tempfile.gettempdir(), 'ampsphere-ros-domains')
    os.makedirs(lock_dir, exist_ok=True)
    candidates = list(_DOMAIN_RANGE)
    random.shuffle(candidates)
    for domain in candidates:
        handle = open(os.path.join(lock_dir, f'{domain}.lock'), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        _held_lock = handle
        return domain
    raise RuntimeError('every ROS_DOMAIN_ID in 1-101 is held by another test run')


def pytest_configure(config):
    if _held_lock is None:
        os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='ampsphere-test-roslog-'))


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}")
