"""Time for the thin nodes: the ROS clock, or under use_sim_time the graph's /clock ticks.

rclpy wakes a timer on simulated time only when its period has passed on the wall clock as
well, so a graph running many times faster than real time would see its timers fire late and
rarely. Under use_sim_time a :class:`NodeClock` therefore subscribes to ``/clock`` itself
and runs every periodic task that is due on each tick, at exactly the simulated times; stamps
and ``now()`` are the tick's time. In real time it hands periodic tasks to ordinary timers.

(A clock-jump callback on rclpy's own /clock subscription would save one callback per tick,
but in about one fast-mode start in five it never fired, leaving a node without time; the
subscription of its own is reliable and fails loudly.)
"""

from builtin_interfaces.msg import Time
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

CLOCK_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)


class _Task:
    def __init__(self, period_ns, callback):
        self.period_ns = period_ns
        self.callback = callback
        self.next_ns = None
        self.cancelled = False

    def cancel(self):
        self.cancelled = True


class NodeClock:

    def __init__(self, node):
        self.node = node
        self.sim = bool(node.get_parameter('use_sim_time').value)
        self.latest_ns = None
        self.tasks = []
        if self.sim:
            node.create_subscription(Clock, '/clock', self.clock_callback, CLOCK_QOS)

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

    def stamp(self):
        t = self.now_ns()
        return Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)

    def create_every_tick(self, callback, period):
        """Under use_sim_time run ``callback()`` on every /clock tick, else every ``period``.

        For outputs that a lockstep simulator waits for at each tick (the ESC states).
        """
        if not self.sim:
            return self.node.create_timer(period, callback)
        task = _Task(1, callback)
        self.tasks.append(task)
        return task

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
        self.tick(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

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
            if t >= task.next_ns:
                task.callback()
                task.next_ns += task.period_ns
                if task.next_ns <= t:
                    task.next_ns = t + task.period_ns
