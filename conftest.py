"""Session-wide isolation for every test of the project (tests/ and the packages' test/).

Before any test runs, this claims a ROS_DOMAIN_ID that no other test run (or demo) on this
machine holds (ampsphere_bringup.domain: an flock per domain id, held for the whole session)
and forces ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so that parallel runs never see each other
and no DDS traffic leaves loopback. Every process a test spawns inherits this environment,
ROS_LOG_DIR included: a temporary directory of the session's, removed when the session ends
(unless the caller set ROS_LOG_DIR). The verbs' daemon is off (AMPSPHERE_NO_DAEMON=1) unless a
test turns it on; its directory (AMPSPHERE_DAEMON_DIR) is the session's, and the daemons in it
are ended when the session ends. The domain's lock file stays (a fixed registry of 101 files
under /tmp/ampsphere-ros-domains; see ampsphere_bringup.domain).

Hypothesis profiles (the property tests, marker ``fuzz``): ``ci``, the default, runs few
examples so that ``make test`` stays short; ``bench`` (``--hypothesis-profile=bench``, what
``make bench`` runs) many. Neither keeps an example database (nothing written to the tree).
"""

import os
import shutil
import tempfile

from ampsphere_bringup.domain import claim_domain_id
from hypothesis import HealthCheck, settings

settings.register_profile('ci', max_examples=30, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile('bench', max_examples=1000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile('ci')  # --hypothesis-profile (hypothesis' pytest plugin) overrides it

_claimed = []
_log_dirs = []  # the ROS_LOG_DIR this session made (removed at its end)
_daemon_dirs = []  # the AMPSPHERE_DAEMON_DIR this session made (its daemons ended at its end)


def pytest_configure(config):
    if not _claimed:
        _claimed.append(claim_domain_id())
        os.environ['ROS_DOMAIN_ID'] = str(_claimed[0])
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    # The verbs answer without their daemon unless a test asks for it (it then gives it a
    # directory of its own and ends the daemons there); a daemon started all the same lives in
    # the session's directory and is ended when the session ends.
    os.environ['AMPSPHERE_NO_DAEMON'] = '1'
    if 'AMPSPHERE_DAEMON_DIR' not in os.environ:
        _daemon_dirs.append(tempfile.mkdtemp(prefix='ampd-'))
        os.environ['AMPSPHERE_DAEMON_DIR'] = _daemon_dirs[-1]
    if 'ROS_LOG_DIR' not in os.environ:
        _log_dirs.append(tempfile.mkdtemp(prefix='ampsphere-test-roslog-'))
        os.environ['ROS_LOG_DIR'] = _log_dirs[-1]


def pytest_unconfigure(config):
    """Remove the session's ROS log directory (every node of the tests logged into it).

    The tests reap their processes before this runs; a test that needs a node's log reads it
    while the test runs. A ROS_LOG_DIR the caller set is the caller's, and stays.
    """
    while _log_dirs:
        shutil.rmtree(_log_dirs.pop(), ignore_errors=True)
    while _daemon_dirs:
        from ampsphere_bringup.ros2cli.daemon import end_daemons
        end_daemons(_daemon_dirs[-1])
        shutil.rmtree(_daemon_dirs.pop(), ignore_errors=True)


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}")
