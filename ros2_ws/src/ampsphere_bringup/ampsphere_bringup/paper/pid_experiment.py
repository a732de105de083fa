"""The PID loops' step responses in AUTO through the graph.

The paper gives no step response: the references are the project's tuning targets.
"""

import math
from typing import Dict

from ampsphere_bag.errors import BagError
import numpy as np

from .graph_runs import GraphRun
from .metrics import settle_time
from .sections import Check, label_axes, new_figure, Section, to_png
from .series import first_time, Run

# ---- PID --------------------------------------------------------------------------------------

PID_RUNS = (GraphRun('pid_speed_step', 'pid_speed_step', 'water'),
            GraphRun('pid_heading_step', 'pid_heading_step', 'land'))


def _setpoint_step(pid, target, tol) -> float:
    t = first_time(pid['t'], np.abs(pid['setpoint'] - target) < tol)
    if t is None:
        raise BagError(f'the setpoint never reached {target:g}')
    return t


def analyse_pid(runs: Dict[str, Run]) -> Section:
    speed_run, heading_run = runs['pid_speed_step'], runs['pid_heading_step']
    roll = speed_run.pid('roll_pid')
    t_step = _setpoint_step(roll, 0.3, 1e-6)
    s = speed_run.state()
    # The hold lasts while the loop's setpoint is 0.3 (20 s by the mission): a window of a
    # fixed length from a stamp the PID publishes at 20 Hz could reach past the step back to 0.
    after = roll['t'] > t_step
    t_back = first_time(roll['t'][after], np.abs(roll['setpoint'][after] - 0.3) > 1e-6)
    t_end = t_step + 20.0 if t_back is None else min(t_back, t_step + 20.0)
    hold = (s['t'] >= t_step) & (s['t'] < t_end)
    settle = settle_time(s['t'][hold], s['speed'][hold], 0.3, 0.03, t_step)
    overshoot = max(0.0, (float(s['speed'][hold].max()) - 0.3) / 0.3 * 100.0)
    spin = heading_run.pid('spin_pid')
    goal = math.pi / 2
    t_turn = _setpoint_step(spin, goal, 1e-3)
    h = heading_run.state()
    turn = (h['t'] >= t_turn) & (h['t'] <= t_turn + 10.0)
    yaw = np.unwrap(h['psi'])
    err_deg = np.degrees(np.abs(yaw - goal))
    final_err = float(np.max(err_deg[(h['t'] >= t_turn + 8.0) & (h['t'] <= t_turn + 10.0)]))
    heading_settle = settle_time(h['t'][turn], np.degrees(yaw[turn]), 90.0, 5.0, t_turn)

    fig, axes = new_figure(1, 2, size=(10.0, 3.6))
    ax = axes[0, 0]
    ax.plot(s['t'] - t_step, s['speed'], label='speed')
    ax.plot(roll['t'] - t_step, roll['setpoint'], '--', label='setpoint')
    ax.axhspan(0.27, 0.33, color='green', alpha=0.1, label='+-0.03 m/s')
    ax.set_xlim(-3.0, 20.0)
    ax.set_title('Speed step on water (roll loop)')
    label_axes(ax, 'time since step [s]', 'speed [m/s]')
    ax = axes[0, 1]
    ax.plot(h['t'] - t_turn, np.degrees(yaw), label='heading')
    ax.plot(spin['t'] - t_turn, np.degrees(spin['setpoint']), '--', label='setpoint')
    ax.axhspan(85.0, 95.0, color='green', alpha=0.1, label='+-5 deg')
    ax.set_xlim(-2.0, 10.0)
    ax.set_title('Heading step on land (spin loop)')
    label_axes(ax, 'time since step [s]', 'heading (ENU yaw) [deg]')
    checks = [
        Check('PID', 'speed step 0 -> 0.3 m/s on water: settling time (+-0.03 m/s)',
              '<= 15 s', settle, 's', 0.0, 15.0, '<= 15 s', source='issue target',
              role='configured'),
        Check('PID', 'speed step: overshoot', '<= 20 %', overshoot, '%', 0.0, 20.0, '<= 20 %',
              source='issue target', role='configured'),
        Check('PID', '90 deg heading step on land: error 8..10 s after the step',
              '<= 5 deg', final_err, 'deg', 0.0, 5.0, '<= 5 deg', source='issue target',
              role='configured'),
        Check('PID', '90 deg heading step: settling time (+-5 deg)', 'settles', heading_settle,
              's', 0.0, 8.0, '<= 8 s (within the hold)', source='issue target',
              role='configured'),
    ]
    metrics = {'speed_settle_s': settle, 'speed_overshoot_percent': overshoot,
               'heading_final_error_deg': final_err, 'heading_settle_s': heading_settle}
    text = ('The pilot switches CH5 to AUTO; the roll and spin PID nodes then drive CH1 / CH2 '
            "through the receiver's overrides, from the setpoints the mission publishes on "
            '<code>setpoint/speed</code> and <code>setpoint/heading</code> (missions '
            '<code>pid_speed_step</code> on water, <code>pid_heading_step</code> on land). '
            "The paper gives no step response; the references are the project's tuning "
            'targets (docs/control.md).')
    return Section('PID', 'PID: speed and heading step responses in AUTO', text,
                   [('Step responses through the graph.', to_png(fig))], checks, metrics)
