"""nice_process lowers every thread of the process, those made before it too (os.nice did not)."""

import os
import subprocess
import sys
import textwrap

import pytest

CHILD = textwrap.dedent("""
    import os, threading
    from ampsphere_view.niceness import nice_process
    started, stop = threading.Event(), threading.Event()
    def work():
        started.set()
        stop.wait()
    early = threading.Thread(target=work)
    early.start()
    started.wait()
    base = os.getpriority(os.PRIO_PROCESS, early.native_id)
    n = nice_process(3)
    print(base, os.getpriority(os.PRIO_PROCESS, threading.get_native_id()),
          os.getpriority(os.PRIO_PROCESS, early.native_id), n)
    stop.set()
""")


@pytest.mark.skipif(not os.path.isdir('/proc/self/task'), reason='Linux threads only')
def test_nice_process_lowers_the_threads_made_before_it():
    out = subprocess.run([sys.executable, '-c', CHILD], capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    base, main, early, count = (int(v) for v in out)
    expected = min(19, base + 3)
    assert main == expected and early == expected  # both threads, not the caller only
    assert count >= 2


def test_nice_process_refuses_a_bad_increment():
    from ampsphere_view.niceness import nice_process
    with pytest.raises(ValueError, match='0-19'):
        nice_process(20)
    assert nice_process(0) == 0
