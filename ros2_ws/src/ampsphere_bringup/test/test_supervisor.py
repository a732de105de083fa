"""The process supervisor behind `ampsphere up`: relays output, reports deaths, leaves nothing."""

import io
import os
import signal
import sys
import time

from ampsphere_bringup.supervisor import Supervisor

PY = sys.executable


def _gone(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # A zombie is gone for our purposes only once reaped; check /proc state.
    try:
        with open(f'/proc/{pid}/stat') as handle:
            return handle.read().split(')')[-1].split()[0] == 'Z'
    except FileNotFoundError:
        return True


def test_stop_escalates_and_reaps_everything(tmp_path):
    """If one child ignores SIGINT and another spawned a grandchild, then shutdown ends all."""
    pidfile = tmp_path / 'grandchild.pid'
    stubborn = ('import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); '
                'print("stubborn up", flush=True); time.sleep(60)')
    parent = ('import subprocess, sys, time; '
              f'p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"]); '
              f'open({str(pidfile)!r}, "w").write(str(p.pid)); print("parent up", flush=True); '
              'time.sleep(60)')
    out = io.StringIO()
    sup = Supervisor(out=out, sigint_grace=0.5, sigterm_grace=0.5, startup_grace=0.0)
    a = sup.start('stubborn', [PY, '-c', stubborn])
    b = sup.start('parent', [PY, '-c', parent])
    deadline = time.monotonic() + 20
    while not (pidfile.exists() and pidfile.read_text()) or 'stubborn up' not in out.getvalue():
        sup._relay(0.05)
        assert time.monotonic() < deadline, out.getvalue()
    grandchild = int(pidfile.read_text())
    sup._stop_signal = signal.SIGINT
    code = sup.run()
    assert code == 0
    for pid in (a.proc.pid, b.proc.pid, grandchild):
        deadline = time.monotonic() + 5
        while not _gone(pid):
            assert time.monotonic() < deadline, f'pid {pid} still alive'
            time.sleep(0.05)
    text = out.getvalue()
    assert '[stubborn] stubborn up' in text and '[parent] parent up' in text
    assert 'SIGTERM: stubborn' in text


def test_a_node_that_dies_is_reported():
    """If a node exits on its own, then the supervisor says so and exits non-zero."""
    out = io.StringIO()
    sup = Supervisor(out=out)
    sup.start('crasher', [PY, '-c', 'import sys; print("bye"); sys.exit(3)'])
    sup.start('sleeper', [PY, '-c', 'import time; time.sleep(60)'])
    code = sup.run(exit_on_death=True)
    assert code == 1
    assert 'node crasher' in out.getvalue() and 'exit code 3' in out.getvalue()
    assert sup.unexpected_deaths == [('crasher', 3)]
    assert not sup.alive()


def test_a_node_still_starting_gets_sigterm_not_sigint():
    """If a node is stopped right after its start, then it gets SIGTERM (no import traceback)."""
    code = ('import signal, sys, time\n'
            'def say(text, code):\n'
            '    print(text, flush=True)\n'
            '    sys.exit(code)\n'
            'signal.signal(signal.SIGINT, lambda *a: say("got INT", 5))\n'
            'signal.signal(signal.SIGTERM, lambda *a: say("got TERM", 0))\n'
            'print("up", flush=True)\n'
            'time.sleep(60)\n')
    out = io.StringIO()
    sup = Supervisor(out=out, startup_grace=30.0)
    sup.start('young', [PY, '-c', code])
    deadline = time.monotonic() + 20
    while '[young] up' not in out.getvalue():
        sup._relay(0.05)
        assert time.monotonic() < deadline, out.getvalue()
    sup._stop_signal = signal.SIGINT
    assert sup.run() == 0
    assert '[young] got TERM' in out.getvalue() and 'got INT' not in out.getvalue()


def test_children_die_with_a_killed_supervisor(tmp_path):
    """If the supervisor is SIGKILLed, then a child that ignores SIGTERM dies all the same.

    Nobody is left to shut a node down cleanly or wait for it: PR_SET_PDEATHSIG sends SIGKILL
    (a node caught in rclpy's shutdown once ignored SIGTERM and ran on for an hour).
    """
    pidfile = tmp_path / 'child.pid'
    stubborn = ('import os, signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); '
                f'open({str(pidfile)!r}, "w").write(str(os.getpid())); time.sleep(60)')
    script = ('import sys, time\n'
              'from ampsphere_bringup.supervisor import Supervisor\n'
              'sup = Supervisor(startup_grace=0.0)\n'
              f'sup.start("stubborn", [sys.executable, "-c", {stubborn!r}])\n'
              'time.sleep(60)\n')
    import subprocess
    sup = subprocess.Popen([PY, '-c', script], start_new_session=True)
    try:
        deadline = time.monotonic() + 20
        while not (pidfile.exists() and pidfile.read_text()):
            assert time.monotonic() < deadline and sup.poll() is None
            time.sleep(0.05)
        child = int(pidfile.read_text())
        os.kill(sup.pid, signal.SIGKILL)
        sup.wait(timeout=10)
        deadline = time.monotonic() + 5
        while not _gone(child):
            assert time.monotonic() < deadline, 'the child outlived its supervisor'
            time.sleep(0.05)
    finally:
        if sup.poll() is None:
            os.killpg(sup.pid, signal.SIGKILL)
            sup.wait()
        if pidfile.exists() and pidfile.read_text() and not _gone(int(pidfile.read_text())):
            os.kill(int(pidfile.read_text()), signal.SIGKILL)
