"""Claim a ROS_DOMAIN_ID that no other run on this machine holds (tests, the demo, benches).

An exclusive ``flock`` on one file per domain id, held while the process lives: parallel
test runs and demos never share a domain, and nothing needs cleaning up after a crash.
"""

import fcntl
import os
import random
import tempfile

# Safe on Linux with the default port mapping: 0-101; 0 is where users' own graphs live.
DOMAIN_RANGE = range(1, 102)
_held = []


def claim_domain_id(candidates=DOMAIN_RANGE, rng=None):
    """Lock and return a free domain id; the lock lasts as long as this process."""
    lock_dir = os.path.join(tempfile.gettempdir(), 'ampsphere-ros-domains')
    os.makedirs(lock_dir, exist_ok=True)
    order = list(candidates)
    (rng or random).shuffle(order)
    for domain in order:
        handle = open(os.path.join(lock_dir, f'{domain}.lock'), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        _held.append(handle)
        return domain
    raise RuntimeError('every ROS_DOMAIN_ID in 1-101 is held by another ampsphere run')
