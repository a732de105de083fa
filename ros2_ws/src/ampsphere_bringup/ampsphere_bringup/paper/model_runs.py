"""Runs of the headless model written as bags in the graph's format (no rclpy).

The paper ran its model alone for Fig. 7 and Fig. 8; these runs do the same and write
``/ampsphere/state`` (ampsphere_msgs/msg/RobotState, header stamps and log times = simulated
time) so that the bags read, play and analyse like a recorded graph run.
"""

from dataclasses import dataclass, field
import os
import shutil
from typing import Dict, Optional, Tuple

from ampsphere_bag.writer import BagWriter
from ampsphere_sim.model.params import default_params
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.state_fields import robot_state_fields
from ampsphere_sim.world import load_world, World

STATE_TOPIC = '/ampsphere/state'
# What the dynamics node offers on its outputs (reliable, volatile, keep last 10).
STATE_QOS = [{'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
              'durability': 'volatile'}]


@dataclass(frozen=True)
class ModelRun:
    """One run of the model with constant inputs (or an ESC duty on the battery).

    :param roll_torque: [N m] constant tau_l on the shell, or None.
    :param roll_duty: [-] constant ESC duty on the rolling motor (voltage = duty x battery
        voltage, as an ESC applies), used when ``roll_torque`` is None.
    :param duration: [s] simulated time; with ``until_empty`` the upper limit.
    :param rate: [Hz] state samples written to the bag.
    :param until_empty: stop when the battery's state of charge reaches 0.
    :param max_step: [s] largest RK4 step (the model's default 1 ms; the long endurance run
        uses 4 ms, which gives the same endurance and position to 2e-5 m, 5x faster).
    :param world: a shipped world's name, a world file's path or a World; None: ``medium``.
    :param duty_schedule: ``((t0, duty0), (t1, duty1), ...)`` [s, -]: the roll ESC duty from
        each time on (t strictly increasing, t0 = 0); replaces ``roll_duty`` when given.
    """

    name: str
    medium: str = 'water'
    overrides: Dict[str, object] = field(default_factory=dict)
    roll_torque: Optional[float] = None
    roll_duty: float = 0.0
    duration: float = 20.0
    rate: float = 100.0
    until_empty: bool = False
    max_step: float = 1e-3
    world: object = None
    duty_schedule: Tuple[Tuple[float, float], ...] = ()

    def duty_at(self, t: float) -> float:
        """Return the roll ESC duty [-] in effect at time ``t`` [s]."""
        duty = self.roll_duty
        for start, value in self.duty_schedule:
            if t + 1e-12 >= start:
                duty = value
        return duty


def _world(run: ModelRun) -> Optional[World]:
    if run.world is None or isinstance(run.world, World):
        return run.world
    return load_world(run.world)


def run_to_bag(run: ModelRun, bag_path: str) -> dict:
    """Simulate ``run`` and write its bag (replacing one there); return a short summary."""
    params = default_params().with_overrides(dict(run.overrides))
    world = _world(run)
    if world is not None:
        sim = Simulator(params, world=world, max_step=run.max_step)
    else:
        sim = Simulator(params, medium=run.medium, max_step=run.max_step)
    if os.path.exists(bag_path):
        shutil.rmtree(bag_path)
    os.makedirs(os.path.dirname(os.path.abspath(bag_path)), exist_ok=True)
    if run.roll_torque is not None:
        sim.set_roll_torque(run.roll_torque)
    out = sim.output()
    dt = 1.0 / run.rate
    k = 0
    with BagWriter(bag_path, compression='zstd') as writer:
        writer.add_topic(STATE_TOPIC, 'ampsphere_msgs/msg/RobotState', STATE_QOS)
        while True:
            t_ns = int(round(out['t'] * 1e9))
            message = robot_state_fields(out.values)
            message['header'] = {'stamp': {'sec': t_ns // 1_000_000_000,
                                           'nanosec': t_ns % 1_000_000_000},
                                 'frame_id': 'ampsphere/odom'}
            writer.write_object(STATE_TOPIC, message, t_ns, sequence=k)
            if out['t'] >= run.duration - 1e-9:
                break
            if run.until_empty and out['battery_soc'] <= 0.0:
                break
            if run.roll_torque is None:
                sim.set_roll_voltage(run.duty_at(out['t']) * out['battery_voltage'])
            k += 1
            out = sim.step(min(k * dt, run.duration) - sim.t)
    return {'t_end': out['t'], 'x': out['x'], 'speed': out['speed'],
            'battery_soc': out['battery_soc']}
