"""The fast mode of the dynamics node: simulated time, /clock and the lockstep.

The node owns simulated time and ticks /clock; with ``speed`` 0 it runs in lockstep with
the electronics.

Each tick waits until the ESC states due by that tick (the receiver updates its ESCs every 20
ms, on the ticks that are multiples of it) have arrived and the pilot's frames (``rc/frame``)
and the autopilot's overrides (``rc/override``) have caught up (:mod:`ampsphere_sim.lockstep`),
so neither the electronics nor the pilot fall behind the physics -- a transmitter that lagged
a simulated second would put the receiver in failsafe. ``speed`` > 0 paces simulated time at
``speed`` x wall time instead.

A node that steps several robots (``fleet_node``) waits for every robot's participants: each
robot's node keeps its own :class:`~ampsphere_sim.lockstep.Lockstep` (its own ESC states,
frames and overrides, read in its namespace), joined in the stepping node's
``lockstep_group`` (:meth:`FastLoop.join_lockstep`). The rules are the single robot's, per
participant: one silent for ``lockstep_timeout`` is dropped (and counted in its own robot's
``lockstep_fallbacks``) while the others are waited for as before.
"""

import gc
import math
import os
import time

from ampsphere_msgs.msg import RcFrame, RcOverride
from ampsphere_ros.clock import running
from ampsphere_ros.latest import header_stamp_ns, LatestMessage
from ampsphere_sim.dynamics_params import fast_slots
from ampsphere_sim.input_checks import check_participant_stamp, FUTURE_TOLERANCE_NS
from ampsphere_sim.lockstep import Lockstep, LockstepGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# The pilot's frames and the autopilot's overrides, whose stamps the lockstep follows.
PARTICIPANT_QOS = QoSProfile(depth=20, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
PARTICIPANT_POLL = 0.0002  # [s] wall: how often the lockstep looks for them while it waits
SERVE_EVERY = 8  # fast mode: serve pending callbacks at least every this many ticks
# [s] wall: while the lockstep waits this long, /clock goes out again (a best-effort tick lost
# on a busy machine would otherwise stall it until lockstep_timeout) and participants whose
# publishers have all left (a mission that ended) are no longer waited for.
LOCKSTEP_NUDGE = 0.02


class FastLoop:
    """Mixin of the dynamics node: simulated time, /clock and the lockstep."""

    def _init_lockstep(self, clock_period):
        self.lockstep = Lockstep(round(clock_period * 1e9))
        for name in ('esc/roll', 'esc/spin'):  # the receiver's ESC updates, on their grid
            self.lockstep.add(name, grid=True)
        self.lockstep.add('rc/frame')     # the pilot's transmitter, at its own rate
        self.lockstep.add('rc/override')  # the autopilot, at its loop rate
        self.lockstep_fallbacks = 0
        # Every lockstep a tick waits for: this node's, and a fleet's other robots'.
        self.lockstep_group = LockstepGroup({self: self.lockstep})
        self._fifo = False  # the simulation thread is on SCHED_FIFO (fast lockstep)
        # Fast mode: the lockstep participants besides the ESCs, of which only the stamps
        # count: read raw, on demand, while the lockstep waits (no callback, no conversion).
        self.participants = {}
        if self.fast:
            self.participants = {name: LatestMessage(self, msg_type, name, PARTICIPANT_QOS,
                                                     raw=True)
                                 for name, msg_type in (('rc/frame', RcFrame),
                                                        ('rc/override', RcOverride))}

    def join_lockstep(self, node):
        """Wait for ``node``'s participants too (a robot this node steps; same tick)."""
        self.lockstep_group.members[node] = node.lockstep

    def _lockstep_label(self, node, name):
        """Name a participant in the log: its topic, with the robot's namespace in a fleet."""
        if len(self.lockstep_group.members) == 1:
            return name
        return f"{node.get_namespace().rstrip('/')}/{name}"

    def _poll_all_participants(self):
        for node in self.lockstep_group.members:
            node.poll_participants()

    def _destroy_participants(self):
        for reader in self.participants.values():
            reader.destroy()

    def poll_participants(self):
        """Note the stamps of the frames and overrides that arrived since the last poll."""
        for name, reader in self.participants.items():
            for data in reader.take_all():
                t_ns = header_stamp_ns(data)
                if t_ns is None or t_ns > self.sim_time_ns + FUTURE_TOLERANCE_NS:
                    self.input_counts.count(name, check_participant_stamp(t_ns,
                                                                          self.sim_time_ns))
                    continue
                self.lockstep.seen(name, t_ns)

    def run_fast(self, executor):
        """Own simulated time: tick /clock, wait for the controllers (lockstep) or pace.

        Each tick publishes the outputs and /clock at t, then (lockstep) serves callbacks until
        the ESC states the step needs have arrived -- those due by t, or with
        ``lockstep_pipeline`` those due by t - clock_period, which the receiver answered while
        the physics stepped -- and the pilot and autopilot have caught up; then it steps to
        the next tick with exactly those ESC states (the newest stamped at or before it).
        """
        period = self.p['clock_period']
        period_ns = round(period * 1e9)
        lag_ns = period_ns if self.p['lockstep_pipeline'] else 0
        substeps, pubs_every = fast_slots(self.p)
        sub_period, sub_ns = period / substeps, period_ns // substeps
        tick = 0
        self._apply_scheduling(physics_thread=False)
        lockstep = self.p['speed'] == 0.0
        fifo = lockstep and bool(self.p['lockstep_fifo'])
        if lockstep:
            self._await_receiver(executor)
            self._lockstep_priority()
        gc.collect()
        gc.freeze()
        self.wall_start = time.monotonic()
        sim_at_start = 0
        while running():
            if tick % pubs_every == 0:
                self.publish_outputs(self.last_output)
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
            speed = self.p['speed']
            needed = self.sim_time_ns
            if speed > 0.0:
                target = self.wall_start + (self.sim_time_ns - sim_at_start) * 1e-9 / speed
                self.spin_until(executor, target)
            else:
                needed = max(0, self.sim_time_ns - lag_ns)
                if not self.wait_lockstep(executor, needed):
                    self._drop_silent(needed)
            if tick % SERVE_EVERY == 0:
                # Services and parameters even while the ESC states were all there already
                # (an idle spin_once costs as much as a callback: not on every tick).
                executor.spin_once(timeout_sec=0.0)
                if fifo and self._fifo != self.lockstep_group.active():
                    self._lockstep_priority()
            while self.paused and running():
                executor.spin_once(timeout_sec=0.05)
                self.wall_start, sim_at_start = time.monotonic(), self.sim_time_ns
                needed = self.sim_time_ns
            self._apply_inputs(needed)
            began = time.monotonic()
            for k in range(substeps):
                if k:  # a tick longer than the state's period: the states in between too
                    self.publish_outputs(self.last_output)
                self.last_output = self.sim.step(sub_period)
                self.sim_time_ns += sub_ns
            self.timing.record(math.inf, began, time.monotonic())
            tick += 1
        gc.unfreeze()

    def _drop_silent(self, needed):
        """After a lockstep timeout: go on without the participants still behind ``needed``.

        Each is counted in its own robot's ``lockstep_fallbacks`` (once per robot and
        timeout); the other participants, of this robot or another, are still waited for.
        """
        gone = self.lockstep_group.drop_lagging(needed)
        for node in {node for node, _ in gone}:
            node.lockstep_fallbacks += 1
        names = ', '.join(self._lockstep_label(node, name) for node, name in gone)
        self.get_logger().info(
            f'lockstep: {names} silent for {self.p["lockstep_timeout"]:g} '
            's; going on without it until it publishes again')
        self._lockstep_priority()

    def _lockstep_priority(self):
        """With ``lockstep_fifo``: SCHED_FIFO for this thread while the lockstep has participants.

        In lockstep the simulation thread blocks every tick until the receiver has answered,
        and the receiver blocks until the next /clock: as SCHED_FIFO threads each runs the
        moment the other is done, where an ordinary thread woken on a busy core waited up to
        a scheduler slice (about 1 ms, a whole tick). Without participants the thread runs
        flat out: then it is an ordinary one, so that it cannot take a core from everything
        else. Off by default: ordinary processes beside the graph get less CPU.
        """
        want = (bool(self.p['lockstep_fifo']) and self.lockstep_group.active()
                and int(self.p['realtime_priority']) > 0)
        if want == self._fifo:
            return
        try:
            if want:
                os.sched_setscheduler(0, os.SCHED_FIFO,
                                      os.sched_param(int(self.p['realtime_priority'])))
            else:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            self._fifo = want
            how = (f"SCHED_FIFO {self.p['realtime_priority']} (lockstep with a receiver)"
                   if want else 'normal scheduling (no lockstep participant)')
            self.get_logger().info(f'simulation thread: {how}')
        except (OSError, AttributeError) as exc:
            self._fifo = want  # do not try again on every check
            if want:
                self.get_logger().info(f'simulation thread: normal (SCHED_FIFO refused: {exc})')

    def wait_lockstep(self, executor, needed):
        """Serve callbacks until every participant has caught up with ``needed`` [ns].

        Every participant of every robot this node steps (``lockstep_group``). Return False
        after ``lockstep_timeout`` of wall time. Every LOCKSTEP_NUDGE of waiting the current
        tick is published again (the nodes' clocks take a repeated tick as a no-op) and a
        lagging participant without publishers is dropped at once.
        """
        group = self.lockstep_group
        self._poll_all_participants()
        if group.ready(needed):
            return True
        start = time.monotonic()
        lagging = group.lagging(needed)
        waiting_for = lagging
        deadline = start + self.p['lockstep_timeout']
        nudge = start + LOCKSTEP_NUDGE
        while running():
            timeout = min(deadline, nudge) - time.monotonic()
            if all(p.name in node.participants for node, p in lagging):
                # Only the read-on-demand ones lag, and nothing will call back: look again
                # shortly, serving callbacks meanwhile (with --one-process the loops' own).
                timeout = min(timeout, PARTICIPANT_POLL)
            executor.spin_once(timeout_sec=max(0.0, timeout))
            self._poll_all_participants()
            lagging = group.lagging(needed)
            if not lagging:  # the wait is charged to the last ones it waited for
                group.charge(waiting_for, time.monotonic() - start)
                return True
            waiting_for = lagging
            now = time.monotonic()
            if now >= deadline:
                group.charge(waiting_for, now - start)
                return False
            if now >= nudge:
                nudge = now + LOCKSTEP_NUDGE
                self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
                self._drop_unpublished(needed)
        return False

    def _drop_unpublished(self, needed):
        """Stop waiting for each lagging participant whose publishers have all left."""
        for node, participant in self.lockstep_group.lagging(needed):
            if node.count_publishers(participant.name) == 0:
                participant.gone = True
                self.get_logger().info(
                    f'lockstep: {self._lockstep_label(node, participant.name)} has no '
                    'publisher left; going on without it until one publishes')

    def _await_receiver(self, executor):
        """Lockstep start: hold simulated time for the receiver to answer a /clock tick.

        Without it the physics would free-run while the graph is still discovering itself,
        and a mission started meanwhile would play out before the electronics exist. In a
        fleet it holds until every robot's receiver has answered. Gives up (going on with the
        receivers there, with a warning naming the others) after ``startup_timeout`` seconds
        of wall time.
        """
        deadline = time.monotonic() + self.p['startup_timeout']
        warned = False
        group = self.lockstep_group
        while running() and group.silent():
            if time.monotonic() > deadline:
                missing = ('' if len(group.members) == 1 else ' for ' + ', '.join(
                    node.get_namespace() for node in group.silent()))
                self.get_logger().warning(
                    f"no receiver answered /clock{missing} within "
                    f"{self.p['startup_timeout']:g} s: running without lockstep until one does")
                return
            if not warned:
                self.get_logger().info('lockstep: holding simulated time for the receiver'
                                       + ('' if len(group.members) == 1 else 's'))
                warned = True
            self.publish_outputs(self.last_output)
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
            self.spin_until(executor, time.monotonic() + 0.05)
        self.get_logger().info('lockstep: receiver present, simulation running')
