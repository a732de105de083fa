"""Fly a scripted mission through the whole graph and record every topic to a bag.

``ampsphere up --clock fast`` (dynamics, receiver + ESCs, PIDs, lockstep on simulated time),
``ampsphere bag record --all --use-sim-time`` and ``ampsphere teleop --mission`` on simulated
time, each in a process group of its own that is ended (and reaped) whatever happens.
"""

from dataclasses import dataclass
import shutil
import subprocess
import time
from typing import Tuple

from ampsphere_bag.bagmeta import load_metadata, topics_from_metadata
from ampsphere_bringup.procs import die_with_parent, end_group

# The mission starts only once the recorder has written messages of these topics, so that a
# bag holds the whole mission (in fast mode, simulated time runs while the graph waits).
READY_TOPICS = ('/ampsphere/state', '/ampsphere/esc/roll', '/ampsphere/receiver/status')


def _recording(bag, topics) -> bool:
    """Whether the bag's metadata.yaml counts messages on every one of ``topics``."""
    info, _ = load_metadata(str(bag))
    counts = topics_from_metadata(info)
    return all((counts.get(name, {}).get('message_count') or 0) > 0 for name in topics)


def _state_count(bag) -> int:
    info, _ = load_metadata(str(bag))
    return topics_from_metadata(info).get(READY_TOPICS[0], {}).get('message_count') or 0


def _pause_and_drain(cli, bag, log, timeout=30.0, quiet_s=1.0):
    """Pause the graph, then wait until the recorder has written what it still had to take.

    In fast lockstep the recorder lags the graph (a reliable reader catching up from the
    publishers' history): stopped straight after teleop, a bag of a fresh clone's demo under
    load ended 7 simulated seconds before its mission did (pid_heading_step: no state in the
    heading's last two seconds). Paused, the graph publishes no more states; once the bag's
    count of them has not moved for ``quiet_s`` (its metadata is rewritten every 0.5 s), the
    recorder has caught up.
    """
    subprocess.run([cli, 'service', 'call', '--no-daemon', '/ampsphere/pause_simulation',
                    'std_srvs/srv/Trigger'], stdout=log, stderr=log, timeout=timeout,
                   preexec_fn=die_with_parent, check=False)
    deadline = time.monotonic() + timeout
    last, since = -1, time.monotonic()
    while time.monotonic() < deadline:
        count = _state_count(bag)
        if count != last:
            last, since = count, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.1)


class GraphRunError(RuntimeError):
    """A graph run could not be completed (the message says why and where the log is)."""


@dataclass(frozen=True)
class GraphRun:
    """One mission through the graph.

    :param sets: ``NODE.PARAM=VALUE`` overrides for ``ampsphere up --set``.
    :param world: a world for ``ampsphere up --world`` (then ``medium`` only describes it).
    """

    name: str
    mission: str
    medium: str
    sets: Tuple[str, ...] = ()
    world: str = ''


def run_mission(cli: str, run: GraphRun, bag, log, *, startup_timeout: float = 60.0,
                mission_timeout: float = 600.0):
    """Run ``run`` and record it to the bag directory ``bag`` (replaced); output to ``log``."""
    if bag.exists():
        shutil.rmtree(bag)
    bag.parent.mkdir(parents=True, exist_ok=True)
    where = ['--world', run.world] if run.world else ['--medium', run.medium]
    # No onboard camera: the recorder subscribes to everything, and the report renders its
    # camera frame from the bag (ampsphere_view) instead of recording 10 JPEGs a second.
    up_cmd = [cli, 'up', '--clock', 'fast', *where, '--exit-on-death', '--no-camera']
    for assignment in run.sets:
        up_cmd += ['--set', assignment]
    log.write(f'\n=== {run.name}: {" ".join(up_cmd[1:])}\n')
    log.flush()
    procs = []
    try:
        # a demo killed without its cleanup must not leave a graph running: each child ends
        # with it (a killed test run left an `up` of the demo running for an hour)
        procs.append(subprocess.Popen(up_cmd, stdout=log, stderr=log, start_new_session=True,
                                      preexec_fn=die_with_parent))
        recorder = subprocess.Popen([cli, 'bag', 'record', '--all', '--use-sim-time',
                                     '-o', str(bag)], stdout=log, stderr=log,
                                    start_new_session=True, preexec_fn=die_with_parent)
        procs.append(recorder)
        deadline = time.monotonic() + startup_timeout
        while not _recording(bag, READY_TOPICS):
            if time.monotonic() > deadline or recorder.poll() is not None:
                raise GraphRunError(f'{run.name}: the recorder did not start recording '
                                    f'{", ".join(READY_TOPICS)}')
            if procs[0].poll() is not None:
                raise GraphRunError(f'{run.name}: ampsphere up exited with status '
                                    f'{procs[0].returncode}')
            time.sleep(0.1)
        try:
            teleop = subprocess.run([cli, 'teleop', '--mission', run.mission, '--clock', 'sim'],
                                    stdout=log, stderr=log, timeout=mission_timeout,
                                    preexec_fn=die_with_parent,
                                    check=False)
        except subprocess.TimeoutExpired:
            raise GraphRunError(f'{run.name}: the mission did not end within '
                                f'{mission_timeout:g} s') from None
        if teleop.returncode != 0:
            raise GraphRunError(f'{run.name}: teleop exited with status {teleop.returncode}')
        if procs[0].poll() is not None:
            raise GraphRunError(f'{run.name}: a node of the graph died during the mission')
        _pause_and_drain(cli, bag, log)
    finally:
        for proc in reversed(procs):
            end_group(proc, grace=20.0)
    return bag
