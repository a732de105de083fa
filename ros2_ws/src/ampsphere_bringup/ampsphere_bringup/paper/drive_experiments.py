"""The paper's driving experiments through the graph.

Fig. 12 (a straight line on water, with and without fins), Fig. 10 (curves on land) and
Table 1 (top speeds, endurance, the radio's ranges).
"""

import math
from typing import Dict, Tuple

from ampsphere_sim.model.fins import touch_lean_angle
from ampsphere_sim.model.params import default_params
import numpy as np

from .graph_runs import GraphRun
from .metrics import curvature_threshold, since, stick_on
from .model_runs import ModelRun
from .sections import Check, INF, label_axes, new_figure, Section, to_png
from .series import first_time, Run, window_mean

DRIVE_CAP = ('the drive that climbs 6 deg turns the shell at its land rate in the water '
             "too, capping the water speed near the wetted skin's 0.42 m/s (docs/model.md, "
             "Table 1's speeds and Fig. 12's times); the Deviation map section tests it over "
             'the bounded coefficients')



# ---- Fig. 12 ----------------------------------------------------------------------------------

FIG12_RUNS = (GraphRun('fig12_16_fins', 'fig12_full_roll', 'water'),
              GraphRun('fig12_no_fins', 'fig12_full_roll', 'water',
                       ('dynamics.model.n_fins=0',)))


def full_roll_metrics(run: Run, hold: float) -> dict:
    """Time to 0.4 m/s and the steady speed of a full-forward run held ``hold`` seconds."""
    state = run.state()
    t_on = stick_on(run)
    t04 = since(t_on, first_time(state['t'], state['speed'] >= 0.4))
    steady = window_mean(state['t'], state['speed'], t_on + hold - 4.0, t_on + hold - 0.5)
    return {'t_on': t_on, 'time_to_0_4': t04, 'steady_speed': steady}


def analyse_fig12(runs: Dict[str, Run]) -> Section:
    fins = full_roll_metrics(runs['fig12_16_fins'], 20.0)
    bare = full_roll_metrics(runs['fig12_no_fins'], 20.0)
    fig, axes = new_figure()
    ax = axes[0, 0]
    for name, label, m in (('fig12_16_fins', '16 fins', fins), ('fig12_no_fins', 'no fins', bare)):
        s = runs[name].state()
        ax.plot(s['t'] - m['t_on'], s['speed'], label=label)
        if math.isfinite(m['time_to_0_4']):
            ax.plot([m['time_to_0_4']], [0.4], 'o', color=ax.lines[-1].get_color())
    ax.axhline(0.4, color='grey', ls='--', lw=0.8, label='0.4 m/s')
    ax.set_xlim(-1.0, 21.0)
    ax.set_title('Speed on water at full rolling-motor output')
    label_axes(ax, 'time since full stick [s]', 'speed [m/s]')
    checks = [
        Check('Fig. 12', 'time to 0.4 m/s, 16 fins', 'about 5 s', fins['time_to_0_4'], 's',
              3.5, 6.5, '5 s +-30 % (read off a plot)', deviation=DRIVE_CAP, role='fitted'),
        Check('Fig. 12', 'time to 0.4 m/s, no fins', 'about 12 s', bare['time_to_0_4'], 's',
              8.4, 15.6, '12 s +-30 % (read off a plot)', deviation=DRIVE_CAP,
              role='fitted'),
        Check('Fig. 12', 'the fins reach 0.4 m/s first (no fins minus fins)', 'yes (7 s)',
              bare['time_to_0_4'] - fins['time_to_0_4'], 's', 1e-3, INF, '> 0',
              deviation=DRIVE_CAP, role='fitted'),
        Check('Fig. 12', 'steady speed, fins / no fins', 'only slightly higher',
              fins['steady_speed'] / bare['steady_speed'], '-', 1.0, 1.15, '1 .. 1.15',
              role='fitted'),
    ]
    metrics = {'time_to_0_4_fins_s': fins['time_to_0_4'],
               'time_to_0_4_no_fins_s': bare['time_to_0_4'],
               'steady_speed_fins': fins['steady_speed'],
               'steady_speed_no_fins': bare['steady_speed']}
    text = ("Through the whole graph in fast lockstep mode: the pilot's transmitter flies the "
            'mission <code>fig12_full_roll</code> (full forward on CH1 for 20 s), the receiver '
            "and the roll ESC put the battery's voltage on the rolling motor (slew-limited), "
            'the dynamics node moves the robot on water, once with 16 fins and once without '
            '(<code>--set dynamics.model.n_fins=0</code>).')
    return Section('Fig. 12', 'Fig. 12: straight line on water, with and without fins', text,
                   [('Speed over time; dots: 0.4 m/s reached.', to_png(fig))], checks, metrics)




# ---- Fig. 10 ----------------------------------------------------------------------------------

FIG10_RUNS = (GraphRun('fig10_below_threshold', 'fig10_curve_gentle', 'land'),
              GraphRun('fig10_above_threshold', 'fig10_curve_tight', 'land'))


def path_curvature(state) -> np.ndarray:
    """[1/m] path curvature |d(course)/dt| / |v| of the ground track (0 below 0.1 m/s)."""
    t = state['t']
    course = np.unwrap(np.arctan2(state['y_dot'], state['x_dot']))
    speed = np.hypot(state['x_dot'], state['y_dot'])
    rate = np.abs(np.gradient(course, t)) if t.size > 1 else np.zeros_like(t)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(speed > 0.1, rate / speed, 0.0)


def analyse_fig10(runs: Dict[str, Run]) -> Section:
    threshold = curvature_threshold()
    fig, axes = new_figure(1, 2, size=(10.0, 4.2))
    traj, curv = axes[0, 0], axes[0, 1]
    results = {}
    for name, label in (('fig10_below_threshold', 'spin stick 0.2'),
                        ('fig10_above_threshold', 'spin stick 0.4')):
        s = runs[name].state()
        kappa = path_curvature(s)
        # The curve is judged while the pilot holds full roll and the robot runs (> 0.2 m/s);
        # coasting to rest the course wanders at a few cm/s, where curvature means nothing.
        esc = runs[name].esc('roll')
        full = np.interp(s['t'], esc['t'], esc['input_us']) > 1900.0
        driving = full & (np.hypot(s['x_dot'], s['y_dot']) > 0.2)
        kappa = np.where(driving, kappa, 0.0)
        touch = s['fins_touch_ground'] > 0.5
        results[name] = {'peak_curvature': float(kappa.max()), 'touch': float(touch.any()),
                         'touch_s': float(np.sum(np.diff(s['t'])[touch[1:]]))}
        line, = traj.plot(s['x'], s['y'], label=label)
        if touch.any():
            traj.plot(s['x'][touch], s['y'][touch], '.', color='red', ms=3)
        curv.plot(s['t'] - stick_on(runs[name]), kappa, color=line.get_color(), label=label)
    traj.plot([], [], '.', color='red', label='fins touch the ground')
    traj.set_aspect('equal', adjustable='datalim')
    traj.set_title('Trajectory on land (start at the origin, east)')
    label_axes(traj, 'x (east) [m]', 'y (north) [m]')
    curv.axhline(threshold, color='red', ls='--', lw=0.8,
                 label=f'fin-contact threshold {threshold:.2f} 1/m')
    curv.set_title('Path curvature of the ground track')
    label_axes(curv, 'time since full stick [s]', 'curvature [1/m]')
    below, above = results['fig10_below_threshold'], results['fig10_above_threshold']
    checks = [
        Check('Fig. 10', 'gentle curve: peak curvature', 'below the threshold',
              below['peak_curvature'], '1/m', 0.3, threshold,
              f'0.3 .. {threshold:.2f} (a real curve, under the threshold)'),
        Check('Fig. 10', 'gentle curve: fins touch the ground', 'no', below['touch'], 'bool',
              0.0, 0.0, 'no'),
        Check('Fig. 10', 'tight curve: peak curvature', 'above the threshold',
              above['peak_curvature'], '1/m', threshold, INF, f'> {threshold:.2f}'),
        Check('Fig. 10', 'tight curve: fins touch the ground', 'yes', above['touch'], 'bool',
              1.0, 1.0, 'yes'),
    ]
    metrics = {'curvature_threshold': threshold,
               'peak_curvature_below': below['peak_curvature'],
               'peak_curvature_above': above['peak_curvature'],
               'fin_contact_s_above': above['touch_s']}
    text = ('Through the graph on land: the pilot rolls at full output and spins the rotator '
            'for 3 s (missions <code>fig10_curve_gentle</code>, spin stick 0.2, and '
            '<code>fig10_curve_tight</code>, spin stick 0.4). Spinning leans the main axis '
            '(gyroscopic precession) and the lean curves the path; above a curvature of '
            f'{threshold:.2f} 1/m (lean {math.degrees(touch_lean_angle(default_params())):.1f}'
            ' deg) a fin reaches the ground, as the paper found (Section 4.3a).')
    return Section('Fig. 10', 'Fig. 10: curvilinear motion on land', text,
                   [('Left: trajectories, red where the fins touch the ground. Right: '
                     'curvature against the fin-contact threshold.', to_png(fig))],
                   checks, metrics)


# ---- Table 1 ----------------------------------------------------------------------------------

VIDEO_START_X = 50.0  # [m] first range leg starts 10 m short of the video range
CONTROL_START_X = 490.0  # [m] second range leg starts 10 m short of the control range
ENDURANCE_DUTY = 0.7  # [-] cruising on water at 70 % rolling-motor output
TABLE1_RUNS = (GraphRun('table1_land_top_speed', 'table1_full_roll_land', 'land'),
               FIG12_RUNS[0],
               GraphRun('table1_range_video', 'range_drive', 'land',
                        (f'dynamics.initial_x={VIDEO_START_X}',)),
               GraphRun('table1_range_control', 'range_drive', 'land',
                        (f'dynamics.initial_x={CONTROL_START_X}',)),
               ModelRun('table1_endurance', medium='water', roll_duty=ENDURANCE_DUTY,
                        duration=3 * 3600.0, rate=0.5, until_empty=True, max_step=4e-3))


def _loss_distance(run: Run, field_name: str, lost, after: float = -INF
                   ) -> Tuple[float, float]:
    """Return (time, distance to the transmitter) where ``lost`` first holds (nans: never).

    Only statuses after ``after`` [s] and after the pilot's first accepted frame count (the
    receiver is in failsafe until the transmitter starts).
    """
    status = run.receiver()
    t_link = first_time(status['t'], status['link_ok'] > 0.5)
    if t_link is None:
        return math.nan, math.nan
    hits = np.flatnonzero(lost(status[field_name]) & (status['t'] >= max(after, t_link)))
    if not hits.size:
        return math.nan, math.nan
    return float(status['t'][hits[0]]), float(status['distance_to_transmitter'][hits[0]])


def analyse_table1(runs: Dict[str, Run]) -> Section:
    land = full_roll_metrics(runs['table1_land_top_speed'], 12.0)
    water = full_roll_metrics(runs['fig12_16_fins'], 20.0)
    video_run, control_run = runs['table1_range_video'], runs['table1_range_control']
    t_video, d_video = _loss_distance(video_run, 'video_link_ok', lambda v: v < 0.5)
    t_lost, d_lost = _loss_distance(control_run, 'frames_lost_out_of_range', lambda v: v > 0)
    t_fs, d_fs = _loss_distance(control_run, 'failsafe', lambda v: v > 0.5, after=t_lost)
    cs = control_run.state()
    final_speed = float(np.max(np.abs(cs['speed'][cs['t'] >= cs['t'][-1] - 1.0])))
    endurance = runs['table1_endurance'].state()
    endurance_min = float(endurance['t'][-1] / 60.0)

    fig, axes = new_figure(1, 2, size=(10.0, 3.6))
    ax = axes[0, 0]
    for name, label, m in (('table1_land_top_speed', 'ground', land),
                           ('fig12_16_fins', 'water (16 fins)', water)):
        s = runs[name].state()
        ax.plot(s['t'] - m['t_on'], s['speed'], label=label)
    ax.set_xlim(-1.0, 21.0)
    ax.set_title('Top speed at full rolling output')
    label_axes(ax, 'time since full stick [s]', 'speed [m/s]')
    ax = axes[0, 1]
    ax.plot(endurance['t'] / 60.0, endurance['battery_voltage'], label='battery voltage')
    ax.set_title(f'Endurance: {ENDURANCE_DUTY:.0%} rolling output on water')
    label_axes(ax, 'time [min]', 'battery voltage [V]')
    speeds_png = to_png(fig)

    fig, axes = new_figure(1, 2, size=(10.0, 3.6))
    legs = ((axes[0, 0], video_run, 'Leg 1: past the video range',
             ((t_video, d_video, 'video lost'),)),
            (axes[0, 1], control_run, 'Leg 2: past the control range',
             ((t_lost, d_lost, 'frames lost'), (t_fs, d_fs, 'failsafe'))))
    for ax, run, title, events in legs:
        st, state = run.receiver(), run.state()
        t0 = stick_on(run)
        ax.plot(st['t'] - t0, st['distance_to_transmitter'], label='distance from the pilot')
        twin = ax.twinx()
        twin.plot(state['t'] - t0, state['speed'], color='grey', lw=0.8, label='speed')
        twin.set_ylabel('speed [m/s]')
        for k, (t, d, what) in enumerate(events):
            if math.isfinite(t):
                ax.plot([t - t0], [d], 'o', color='red' if k else 'orange',
                        label=f'{what} at {d:.1f} m')
        ax.set_xlim(left=-1.0)
        ax.set_title(title)
        label_axes(ax, 'time since full stick [s]', 'distance [m]')
    range_png = to_png(fig)
    checks = [
        Check('Table 1', 'top speed on ground', '0.6 m/s', land['steady_speed'], 'm/s',
              0.54, 0.66, '+-10 %', role='fitted'),
        Check('Table 1', 'top speed on water (16 fins)', '0.4 m/s', water['steady_speed'],
              'm/s', 0.36, 0.44, '+-10 %', deviation=DRIVE_CAP, role='fitted'),
        Check('Table 1', 'water / ground speed', 'about 70 %',
              water['steady_speed'] / land['steady_speed'], '-', 0.6, 0.8, '0.6 .. 0.8',
              deviation=DRIVE_CAP, role='fitted'),
        Check('Table 1', 'endurance on a full battery (model, 70 % duty on water)', 'about 1 h',
              endurance_min, 'min', 45.0, 75.0, '60 min +-25 %', role='configured'),
        Check('Table 1', 'camera video lost at', '60 m', d_video, 'm', 59.5, 60.5, '+-0.5 m',
              role='configured'),
        Check('Table 1', 'control lost (frames dropped) at', '500 m', d_lost, 'm',
              499.5, 500.5, '+-0.5 m', role='configured'),
        Check('Table 1', 'failsafe after control loss', 'the robot stops',
              since(t_lost, t_fs), 's', 0.0, 1.1, 'within failsafe_timeout 1 s + 0.1 s',
              role='configured'),
        Check('Table 1', 'speed in the last second after the failsafe', 'the robot stops',
              final_speed, 'm/s', 0.0, 0.01, '< 0.01 m/s'),
    ]
    metrics = {'top_speed_ground': land['steady_speed'], 'top_speed_water': water['steady_speed'],
               'endurance_min': endurance_min, 'video_lost_m': d_video,
               'control_lost_m': d_lost, 'failsafe_m': d_fs, 'final_speed': final_speed}
    text = ('Top speeds through the graph in fast mode (full forward on CH1; water: the Fig. 12 '
            'run with fins). Range: the robot drives straight away from the pilot on land; '
            f'to keep the demo short the legs start {VIDEO_START_X:g} m and '
            f'{CONTROL_START_X:g} m from the transmitter (<code>--set dynamics.initial_x</code>) '
            'and cross the video range (60 m) and the control range (500 m). Beyond 500 m the '
            'receiver gets no frame, enters failsafe after its 1 s timeout, puts both ESCs to '
            'neutral and the robot stops. Endurance: the model with its battery, rolling on '
            f'water at {ENDURANCE_DUTY:.0%} ESC duty until the battery is empty.')
    return Section('Table 1', 'Table 1: speeds, endurance and range', text,
                   [('Left: top speed on ground and on water. Right: battery voltage over the '
                     'endurance run.', speeds_png),
                    ('The two range legs: distance from the pilot (left axis) and speed (grey, '
                     'right axis); dots where the links are lost.', range_png)],
                   checks, metrics)
