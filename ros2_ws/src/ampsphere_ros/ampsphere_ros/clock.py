"""Time and executors for the thin nodes.

rclpy wakes a timer on simulated time only when its period has passed on the wall clock as
well, so a graph running many times faster than real time would see its timers fire late and
rarely. Under use_sim_time a :class:`NodeClock` therefore runs every periodic task that is due
on each ``/clock`` tick, at exactly the simulated times; stamps and ``now()`` are the tick's
time. In real time it hands periodic tasks to ordinary timers.

The ticks come from one ``/clock`` subscription per node: NodeClock replaces the node's
TimeSource subscription (rclpy's, there under use_sim_time anyway) by its own, which updates
rclpy's clock and then runs the due tasks -- one callback a tick, not two (each callback is
most of a node's cost per tick in fast mode). Its own keeps 10 ticks where rclpy's keeps 1:
a node that falls a tick behind (the receiver while the pipelined physics steps on) still
sees every tick, in order. A task runs on the first tick at or after each whole multiple of
its period (every node's tasks of one period fall on the same ticks; a lockstep simulation
relies on it). (A clock-jump callback was tried for the same saving and in
about one fast-mode start in five never fired.) Where rclpy's subscription is not there
(another rclpy), NodeClock subscribes beside it.

:func:`make_executor` picks the executor: rclpy's EventsExecutor (experimental in Jazzy)
serves a callback in about 0.03 ms against 0.3 ms for the SingleThreadedExecutor, which sets
both the fast graph's speed and the real-time teleop latency; :func:`run_node` runs a node on
it, :func:`run_nodes` one or several nodes of which the first with a ``run`` method (the
dynamics node's physics loop) drives the executor.
"""

import gc
import os
import signal
import threading
import time

from builtin_interfaces.msg import Time
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from ampsphere_ros.paramspec import ParamSpec

# Best effort (any /clock publisher matches: the dynamics node, a bag player) with depth 10.
CLOCK_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)


CATCH_UP = 4  # a periodic task runs at most this many times more on one tick to catch up


class _Task:
    def __init__(self, period_ns, callback):
        self.period_ns = period_ns
        self.callback = callback
        self.next_ns = None
        self.cancelled = False

    def cancel(self):
        self.cancelled = True


def clock_msg_ns(msg):
    """Return a rosgraph_msgs/Clock's time [ns], or None if it is no valid time.

    Valid: sec >= 0 and nanosec < 1e9 (what rclpy's Time accepts, normalised). A time far
    ahead or behind is valid: a jump, which the nodes treat as one (a reset going back).
    """
    sec, nanosec = msg.clock.sec, msg.clock.nanosec
    if sec < 0 or not 0 <= nanosec < 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


class NodeClock:

    def __init__(self, node):
        self.node = node
        self.sim = bool(node.get_parameter('use_sim_time').value)
        self.latest_ns = None
        self.tasks = []
        self.rejected = 0  # /clock messages refused: a negative time or nanosec >= 1e9
        if self.sim and not self._chain_to_time_source():
            node.create_subscription(Clock, '/clock', self.clock_callback, CLOCK_QOS)

    def _chain_to_time_source(self):
        """Replace rclpy's /clock subscription by one that also ticks; False if not there."""
        time_source = getattr(self.node, '_time_source', None)
        old = getattr(time_source, '_clock_sub', None)
        update_ros_time = getattr(time_source, 'clock_callback', None)
        if old is None or not callable(update_ros_time):
            return False

        def on_clock(msg):
            if clock_msg_ns(msg) is None:
                # rclpy's Time.from_msg raises on a negative second, in the callback: one
                # such message from any participant used to kill every sim-time node.
                self.rejected += 1
                return
            update_ros_time(msg)
            self.clock_callback(msg)

        self.node.destroy_subscription(old)
        time_source._clock_sub = self.node.create_subscription(Clock, '/clock', on_clock,
                                                               CLOCK_QOS)
        return True

    @property
    def started(self):
        """False under use_sim_time until the first /clock tick (node time is not known)."""
        return not self.sim or self.latest_ns is not None

    def now_ns(self):
        if self.sim:
            return self.latest_ns if self.latest_ns is not None else 0
        return self.node.get_clock().now().nanoseconds

    def now(self):
        """Return the node time [s]."""
        return self.now_ns() * 1e-9

    def stamp(self, at_ns=None):
        """Return a stamp of node time now, or of ``at_ns`` [ns] (when a snapshot was taken).

        Stamping a message with the time its data was computed keeps the two equal however
        long the process was descheduled in between. Nanoseconds, not float seconds: at
        1.8e9 s (the real-time graph's epoch) a float second is 240 ns coarse, and the
        lockstep needs its ESC stamps exactly on the tick grid.
        """
        t = self.now_ns() if at_ns is None else int(at_ns)
        return Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)

    def create_periodic(self, period, callback):
        """Run ``callback()`` every ``period`` [s] of node time; return a cancellable handle."""
        if not self.sim:
            return self.node.create_timer(period, callback)
        task = _Task(int(round(period * 1e9)), callback)
        self.tasks.append(task)
        return task

    def destroy_periodic(self, handle):
        if self.sim:
            handle.cancel()
            self.tasks = [t for t in self.tasks if t is not handle]
        else:
            handle.cancel()
            self.node.destroy_timer(handle)

    def clock_callback(self, msg):
        t = clock_msg_ns(msg)
        if t is None:
            self.rejected += 1
            return
        self.tick(t)

    def tick(self, t):
        """Run the periodic tasks due at simulated time ``t`` [ns]."""
        if self.latest_ns is not None and t < self.latest_ns:
            for task in self.tasks:
                task.next_ns = None  # time jumped back: start the schedules afresh
        self.latest_ns = t
        for task in list(self.tasks):
            if task.cancelled:
                continue
            if task.next_ns is None:
                # Align to whole periods, so every node's tasks fall on the same ticks.
                task.next_ns = -(-t // task.period_ns) * task.period_ns
            if t >= task.next_ns and t - task.next_ns > CATCH_UP * task.period_ns:
                task.next_ns = t  # far behind (a jump ahead): once, then on from here
            while t >= task.next_ns and not task.cancelled:
                # A task of a shorter period than the tick runs as often as it was due (a
                # 70 Hz transmitter on 20 ms ticks sends 70 frames a second, in pairs).
                task.callback()
                task.next_ns += task.period_ns


def realtime_priority_spec(default, what):
    """Return the ``realtime_priority`` parameter of a node whose process may run SCHED_FIFO."""
    return ParamSpec('realtime_priority', default, '-',
                     f'SCHED_FIFO priority (1-99) of the whole {what} process, if the system '
                     'allows it (root or CAP_SYS_NICE; else normal scheduling, logged), so '
                     'that in fast lockstep it runs the moment its /clock tick arrives; 0 = '
                     'normal scheduling; read at start', min=0, max=99, read_only=True)


def start_realtime(priority):
    """Validate ``priority`` (0-99, else ValueError) and apply it; return the note."""
    if isinstance(priority, bool) or not isinstance(priority, int) or not 0 <= priority <= 99:
        raise ValueError(f'realtime_priority must be an integer 0-99, got {priority!r}')
    return realtime_scheduling(priority)


def realtime_scheduling(priority, middleware_only=False):
    """Put the threads of this process on SCHED_FIFO ``priority``, if the system allows it.

    For a node on a latency path: the receiver (frame in, ESC states out); optionally, in
    fast lockstep, its participants, each of which blocks until the one before it has
    published: its threads then run the moment they are woken, where an ordinary thread on a
    busy core waits up to a scheduler slice (about 1 ms). ``middleware_only``: all but the
    calling thread (the middleware's, which hand each message over). Needs root or
    CAP_SYS_NICE; return a one-line note of what was done.
    """
    if priority <= 0:
        return 'normal scheduling'
    me = threading.get_native_id()
    done = 0
    try:
        for tid in os.listdir('/proc/self/task'):
            if middleware_only and int(tid) == me:
                continue
            try:
                os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(priority))
                done += 1
            except ProcessLookupError:
                pass  # the thread has ended meanwhile
    except (OSError, AttributeError) as exc:
        return f'normal scheduling (SCHED_FIFO refused: {exc})'
    return f'SCHED_FIFO {priority} ({done} {"middleware " if middleware_only else ""}threads)'


def make_executor(sim=True):
    """Return a new executor for a node: the EventsExecutor, unless told otherwise.

    ``AMPSPHERE_EXECUTOR=single|events`` chooses; ``sim=False`` (a keyboard pilot spinning in
    a thread, where only rclpy's own SIGINT handling ends the spin) takes the single one.
    """
    choice = os.environ.get('AMPSPHERE_EXECUTOR', 'events' if sim else 'single')
    if choice == 'single':
        return SingleThreadedExecutor()
    from rclpy.experimental.events_executor import EventsExecutor
    return EventsExecutor()


# The simulator's state: a graph that publishes it without /clock runs on wall time.
STATE_TYPE = 'ampsphere_msgs/msg/RobotState'
CLOCK_LOOKUP_TIMEOUT = 10.0  # [s] wall: how long to look for a graph at all
# [s] wall: a state publisher this long without /clock is a graph on wall time. Above Fast
# DDS's default heartbeat period of a reliable writer (3 s), after which a lost discovery
# message (the /clock publisher's, sent with the state's) is repaired.
CLOCK_LOOKUP_SETTLE = 4.0


# What a command with --clock auto says before it looks.
CLOCK_LOOKUP_NOTE = (f'looking for the graph and its /clock (up to {CLOCK_LOOKUP_TIMEOUT:g} s; '
                     '--clock sim or realtime decides without looking)')


def clock_decision(elapsed, clock_seen, state_seen_at, timeout=CLOCK_LOOKUP_TIMEOUT,
                   settle=CLOCK_LOOKUP_SETTLE):
    """Whether a graph runs on /clock, from what discovery has shown so far (pure).

    ``elapsed`` [s] since the lookup began; ``clock_seen``: a /clock publisher is known;
    ``state_seen_at`` [s, on the same count] when a publisher of the simulator's state was
    first seen (None: not yet). Return True (simulated time), False (wall time) or None
    (look again). A /clock publisher decides at once; the simulator's state for ``settle`` s
    with no /clock beside it (the same process publishes both: their discovery comes
    together) is a graph on wall time; nothing of either by ``timeout``, no graph (yet).

    >>> clock_decision(0.3, True, None), clock_decision(1.0, False, 0.4)
    (True, None)
    >>> clock_decision(4.5, False, 0.4), clock_decision(10.0, False, None)
    (False, False)
    """
    if clock_seen:
        return True
    if state_seen_at is not None and elapsed - state_seen_at >= settle:
        return False
    if elapsed >= timeout:
        return False
    return None


def clock_is_published(timeout=CLOCK_LOOKUP_TIMEOUT, settle=CLOCK_LOOKUP_SETTLE):
    """Return whether the graph runs on simulated time: a node publishes ``/clock``.

    Decided by :func:`clock_decision` as discovery shows the graph: at once when ``/clock``
    has a publisher, ``settle`` s after the simulator's state is seen without one, else
    after ``timeout`` s (no graph found: wall time). A fixed wait was either long for a graph
    on wall time or, on a loaded machine, too short to discover a graph on /clock (3 s was
    once). Looks from an rclpy context of its own, shut down before it returns, so that the
    caller may ``rclpy.init`` afterwards as if it had not run.
    """
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('ampsphere_clock_probe', context=context,
                                 start_parameter_services=False)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        start = time.monotonic()
        state_seen_at = None
        while True:
            elapsed = time.monotonic() - start
            if state_seen_at is None and _publishes_type(node, STATE_TYPE):
                state_seen_at = elapsed
            decided = clock_decision(elapsed, node.count_publishers('/clock') > 0,
                                     state_seen_at, timeout, settle)
            if decided is not None:
                return decided
            executor.spin_once(timeout_sec=0.05)
    finally:
        context.try_shutdown()


def sim_time_chosen(choice, say=None):
    """Whether ``--clock CHOICE`` means simulated time (the CLIs' ``auto|realtime|sim``).

    ``sim`` yes, ``realtime`` no; ``auto`` looks (:func:`clock_is_published`), first passing
    :data:`CLOCK_LOOKUP_NOTE` to ``say`` (a callable taking the text), if given.
    """
    if choice == 'auto':
        if say is not None:
            say(CLOCK_LOOKUP_NOTE)
        return clock_is_published()
    return choice == 'sim'


def _publishes_type(node, type_name):
    """Whether some topic of ``type_name`` has a publisher (as discovery shows it now)."""
    return any(type_name in types and node.count_publishers(name) > 0
               for name, types in node.get_topic_names_and_types())


# Set by SIGINT or SIGTERM in a process run by run_node or run_nodes: the spin loops end.
_stop_requested = threading.Event()


def running():
    """Whether a spin loop should go on: rclpy is up and no SIGINT or SIGTERM has come.

    The loops of :func:`run_node` and :func:`run_nodes` (and the dynamics node's physics
    loops they drive) test this between callbacks. rclpy's own signal handler would instead
    raise KeyboardInterrupt inside whatever callback runs, which the EventsExecutor reports as
    a FATAL "Exception in '...' callback" (and a shutdown racing a callback's publish, as an
    error): a Ctrl-C that looks like a crash. Each loop waits at most 0.5 s between tests.
    """
    return rclpy.ok() and not _stop_requested.is_set()


def _init_stopping_on_signals(args):
    """``rclpy.init`` without rclpy's signal handlers; SIGINT and SIGTERM end ``running()``.

    Return the handlers replaced, for :func:`_restore_signals`.
    """
    _stop_requested.clear()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return {sig: signal.signal(sig, lambda *_: _stop_requested.set())
            for sig in (signal.SIGINT, signal.SIGTERM)}


def _restore_signals(previous):
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def run_node(node_class, args=None):
    """Create ``node_class()`` and spin it on :func:`make_executor`; bad parameters exit 2.

    A user's bad parameter is one fatal line and exit code 2 (only the construction maps
    ValueError to it: an exception from a callback while spinning is a crash, with its
    traceback). SIGINT and SIGTERM end the spin between callbacks (:func:`running`).
    """
    previous = _init_stopping_on_signals(args)
    node = None
    try:
        try:
            node = node_class()
        except (ValueError, ParameterException) as exc:
            rclpy.logging.get_logger(node_class.__name__).fatal(str(exc).splitlines()[0])
            return 2
        executor = make_executor()
        executor.add_node(node)
        gc.collect()
        gc.freeze()  # what exists now is never traversed again: collections stay short
        while running():
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    finally:
        _restore_signals(previous)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def run_nodes(build, logger_name, args=None, errors=()):
    """Build nodes, serve them on one executor until shutdown; return the exit status.

    ``build(nodes)`` appends each node it makes to ``nodes`` (so that a failure part way
    still destroys those made before). The first node with a ``run(executor)`` method (the
    dynamics node's physics loop, which serves every node's callbacks between its steps)
    drives the executor; without one, the executor spins. A user's mistake -- ValueError or
    ParameterException (a bad parameter, world or argument), or one of ``errors`` -- raised
    while building is one fatal line under ``logger_name`` and exit status 2. SIGINT and
    SIGTERM end the loops between callbacks (:func:`running`; the drivers' loops test it
    too) and exit 0, as does an external shutdown; an exception from a callback is a crash
    (raised). The nodes are destroyed in reverse order and rclpy shut down in every case.
    """
    previous = _init_stopping_on_signals(args)
    nodes = []
    try:
        try:
            build(nodes)
        except (ValueError, ParameterException, *errors) as exc:
            rclpy.logging.get_logger(logger_name).fatal(str(exc).splitlines()[0])
            return 2
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        drivers = [node for node in nodes if callable(getattr(node, 'run', None))]
        if drivers:
            drivers[0].run(executor)
        else:
            while running():
                executor.spin_once(timeout_sec=0.5)
    except ExternalShutdownException:
        pass
    finally:
        _restore_signals(previous)
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
