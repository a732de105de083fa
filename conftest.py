"""Session-wide isolation for every test of the project (tests/ and the packages' test/).

Before any test runs, this claims a ROS_DOMAIN_ID that no other test run (or demo) on this
machine holds (ampsphere_bringup.domain: an flock per domain id, held for the whole session)
and forces ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so that parallel runs never see each other
and no DDS traffic leaves loopback. Every process a test spawns inherits this environment.

Hypothesis profiles (the property tests, marker ``fuzz``): ``ci``, the default, runs few
examples so that ``make test`` stays short; ``bench`` (``--hypothesis-profile=bench``, what
``make bench`` runs) many. Neither keeps an example database (nothing written to the tree).
"""

import os
import tempfile

from ampsphere_bringup.domain import claim_domain_id
from hypothesis import HealthCheck, settings

settings.register_profile('ci', max_examples=30, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile('bench', max_examples=1000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile('ci')  # --hypothesis-profile (hypothesis' pytest plugin) overrides it

_claimed = []


def pytest_configure(config):
    if not _claimed:
        _claimed.append(claim_domain_id())
        os.environ['ROS_DOMAIN_ID'] = str(_claimed[0])
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='ampsphere-test-roslog-'))


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}")
