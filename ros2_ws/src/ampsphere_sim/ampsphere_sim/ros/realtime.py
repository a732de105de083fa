"""The real-time loop of the dynamics node: one physics step every ``physics_dt`` of wall time.

Also the scheduling both loops share (SCHED_FIFO for the physics thread and the middleware
threads, CPU affinity, fine timer slack) and :meth:`RealtimeLoop.spin_until`.
"""

import ctypes
import gc
import os
import threading
import time

from ampsphere_ros.clock import running
from ampsphere_sim.dynamics_params import parse_cpus

# AMPSPHERE_DEBUG_MISSES=1: log every deadline miss of the real-time loop (its delay and cost).
DEBUG_MISSES = os.environ.get('AMPSPHERE_DEBUG_MISSES', '') not in ('', '0')


def _fine_timer_slack():
    """Ask Linux for 1 us timer slack (default 50 us): sleeps end closer to each deadline."""
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(29, 1000)  # PR_SET_TIMERSLACK
    except OSError:
        pass


class RealtimeLoop:
    """Mixin of the dynamics node: the physics loop against the wall clock."""

    def spin_until(self, executor, deadline, condition=None):
        """Serve callbacks until the monotonic ``deadline`` (or ``condition()`` holds)."""
        while running():
            if condition is not None and condition():
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return False
            executor.spin_once(timeout_sec=remaining)
        return False

    def run_realtime(self, executor):
        """Step every physics_dt against the wall clock, serving callbacks in between.

        One thread does both, cooperatively: between two steps the executor serves callbacks
        (they only store inputs) until ``callback_guard`` before the next step's start, then
        the thread sleeps to the start, steps and publishes. With a callbacks thread beside
        the loop the two fought over the GIL (a waiting step lost up to a callback's length,
        0.3 ms with the SingleThreadedExecutor, and more when the other thread was preempted):
        12 % deadline misses with the whole graph running. The thread runs under SCHED_FIFO
        when ``realtime_priority`` > 0 and the system allows it, and on ``cpu_affinity``.
        """
        dt = self.p['physics_dt']
        guard = self.p['callback_guard']
        steps_per_pub = max(1, round(1.0 / (self.p['publish_rate_hz'] * dt)))
        _fine_timer_slack()
        self._apply_scheduling()
        self.publish_outputs(self.last_output)  # the start state; first publications are slow
        gc.collect()
        gc.freeze()  # what exists now is never collected: full collections stay short
        self.wall_start = time.monotonic()
        next_start = self.wall_start
        k = 0
        while running():
            if self.paused:
                executor.spin_once(timeout_sec=0.01)
                next_start = time.monotonic()
                continue
            while True:  # callbacks until shortly before the step
                remaining = next_start - guard - time.monotonic()
                if remaining <= 0.0:
                    break
                executor.spin_once(timeout_sec=remaining)
            delay = next_start - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            began = time.monotonic()
            self._apply_inputs()
            out = self.sim.step(dt)
            self.last_output = out
            k += 1
            published = k % steps_per_pub == 0
            if published:
                self.publish_outputs(out, housekeeping=False)
            finished = time.monotonic()
            if self.timing.record(next_start + dt, began, finished, next_start) and DEBUG_MISSES:
                self.get_logger().info(
                    f'deadline miss: step {k} began {1e6 * (began - next_start):.0f} us late, '
                    f'took {1e6 * (finished - began):.0f} us')
            if published:  # battery and diagnostics: after the step, not within its deadline
                self.publish_housekeeping(out.values, self._state.header.stamp)
            next_start += dt
            if finished - next_start > 0.1:  # hopelessly behind (suspended?): resync
                self.timing.resyncs += 1
                next_start = finished
        gc.unfreeze()  # let shutdown finalise everything in order again

    def _apply_scheduling(self, physics_thread=True):
        """Put the physics thread on SCHED_FIFO and the chosen CPUs, as far as allowed.

        The process's other threads (the middleware's: receive, events, discovery) go on
        SCHED_FIFO one priority below: a publication from the physics thread takes locks they
        also take (acknowledgements of the reliable outputs), and a holder preempted by an
        ordinary process stalled a step by 1-2 ms (0.3 % misses with the graph running).
        ``physics_thread=False`` (fast mode; :meth:`_lockstep_priority` sets the thread's own
        priority): only the middleware threads, which hand every message over to the
        executor (0.05 ms a hop, several ms on a busy machine).
        """
        notes = []
        priority = int(self.p['realtime_priority'])
        if priority > 0:
            try:
                if physics_thread:
                    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
                others = 0
                for tid in os.listdir('/proc/self/task'):
                    if int(tid) != threading.get_native_id():
                        try:
                            os.sched_setscheduler(int(tid), os.SCHED_FIFO,
                                                  os.sched_param(max(1, priority - 1)))
                            others += 1
                        except ProcessLookupError:
                            pass  # a thread that has ended meanwhile
                notes.append((f'SCHED_FIFO {priority}, ' if physics_thread else 'normal, ')
                             + f'{others} middleware threads SCHED_FIFO {max(1, priority - 1)}')
            except (OSError, AttributeError) as exc:
                notes.append(f'normal scheduling (SCHED_FIFO refused: {exc})')
        if not physics_thread:
            if notes:
                self.get_logger().info('simulation thread: ' + ', '.join(notes))
            return
        cpus = parse_cpus(self.p['cpu_affinity'])
        if cpus:
            try:
                os.sched_setaffinity(0, cpus)
                notes.append(f'CPUs {cpus}')
            except (OSError, ValueError) as exc:
                notes.append(f'any CPU (affinity refused: {exc})')
        if notes:
            self.get_logger().info('physics thread: ' + ', '.join(notes))
