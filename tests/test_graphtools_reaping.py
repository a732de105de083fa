"""A test process that dies without its teardown leaves none of the processes it started.

``graphtools.Processes`` reaps its processes in the fixtures' teardown; when the test process
itself is SIGKILLed (a pytest worker killed from outside: no teardown runs), the kernel ends
them (``PR_SET_PDEATHSIG``). Here a stand-in test process starts one ``./ampsphere exec`` child
through Processes, as the graph tests do, and is killed.
"""

import os
import signal
import subprocess
import sys
import textwrap

from graphtools import alive, ROOT, wait_for

STAND_IN = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    from graphtools import Processes
    child = Processes().start([sys.argv[2], 'exec', 'sleep', '120'])
    print(child.pid, flush=True)
    sys.stdin.read()  # until the test kills us
""")


def test_a_killed_test_process_takes_its_children_with_it():
    """If a child outlived its SIGKILLed parent, then this fails (and ends it)."""
    parent = subprocess.Popen([sys.executable, '-c', STAND_IN, str(ROOT / 'tests'),
                               str(ROOT / 'ampsphere')], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, start_new_session=True)
    child = None
    try:
        child = int(parent.stdout.readline())
        wait_for(lambda: _command(child).startswith('sleep'), 30, message='the child to exec')
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
        wait_for(lambda: not alive(child), 10, message='the orphan to be ended by the kernel')
    finally:
        if child is not None and alive(child) and _command(child).startswith('sleep'):
            os.killpg(child, signal.SIGKILL)  # its own group, started by this test
        if parent.poll() is None:
            parent.kill()
        parent.wait(10)
        parent.stdout.close()
        parent.stdin.close()


def _command(pid):
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as stream:
            return stream.read().replace(b'\0', b' ').decode()
    except OSError:
        return ''
