"""Opt-in pytest plugin: starve the test process's own threads, as a loaded machine does.

``./ampsphere exec python3 -m pytest -p helpers.starve tests/test_graph_behaviour.py`` runs
the tests beside a thread that holds the GIL for ``STARVE_HOLD_S`` seconds (default 0.7) every
``STARVE_EVERY_S`` (default 1.5) after ``STARVE_AFTER_S`` (default 8): the thread switch
interval is raised to the hold, so the probe's spin thread and transmitter wait out each hold,
as they did when a CI machine descheduled them. A graph test that passes only when its
process is never stalled fails here. Not part of ``make test`` (a diagnostic: see
docs/reliability.md, "A starved test process").
"""

import os
import sys
import threading
import time

HOLD_S = float(os.environ.get('STARVE_HOLD_S', '0.7'))
EVERY_S = float(os.environ.get('STARVE_EVERY_S', '1.5'))
AFTER_S = float(os.environ.get('STARVE_AFTER_S', '8.0'))


def _hog():
    time.sleep(AFTER_S)
    while True:
        began = time.monotonic()
        while time.monotonic() - began < HOLD_S:
            pass  # pure bytecode: keeps the GIL for the whole switch interval
        time.sleep(EVERY_S)


def pytest_configure(config):
    sys.setswitchinterval(HOLD_S + 0.1)
    threading.Thread(target=_hog, name='starve', daemon=True).start()
