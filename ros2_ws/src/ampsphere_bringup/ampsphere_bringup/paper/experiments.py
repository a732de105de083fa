"""The paper's six experiments: their runs, their analysis from the bags, their checks.

Each experiment lists the runs it needs (graph missions through the whole electronics chain,
or headless model runs, as the paper ran its model alone), then turns the bags into figures
and checks. A check compares one simulated number with the paper's value (or, for the PID
loops, the project's target) inside a stated tolerance interval; a known deviation, explained
in docs/model.md, is reported as what it is, never bent into a pass.
"""

from dataclasses import dataclass, field
import io
import math
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from ampsphere_bag.errors import BagError
from ampsphere_sim.model.fins import touch_lean_angle
from ampsphere_sim.model.params import default_params
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from .graph_runs import GraphRun
from .model_runs import ModelRun
from .series import first_time, Run, window_mean

INF = math.inf
TAU_L = 0.4  # [N m] the paper's rolling torque of Fig. 7 and Fig. 8
M_R = default_params().m_r  # [kg] nominal rotator mass


DRIVE_CAP = ('the drive that climbs 6 deg turns the shell at its land rate in the water '
             "too, capping the water speed near the wetted skin's 0.42 m/s (docs/model.md, "
             "Table 1's speeds and Fig. 12's times); the Deviation map section tests it over "
             'the bounded coefficients')


ROTOR_SPIN_UP = ("the roll motor's rotor reflected through the 300:1 gear (J_m N^2 = 0.27 kg m^2, "
                 "8.8 x the shell) makes the 0.4 N m run a slow spin-up, steady only after "
                 "about 30 s: over 15..20 s theta still drifts towards its balance "
                 "(peak-to-peak), it does not oscillate (docs/model.md, Fig. 7)")


# A pass's worth: 'fitted' (ampsphere calibrate fitted the model to it, or it follows from
# fitted ones), 'configured' (a parameter sets it: ranges, timeouts, battery, PID gains).
ROLES = {'fitted': 'fitted target', 'configured': 'configured value',
         'prediction': 'prediction'}


@dataclass
class Check:
    """One number of the report against its reference.

    ``value`` is in ``unit`` (unit ``bool``: 0 / 1, shown no / yes); it passes when
    ``lo <= value <= hi``.
    ``deviation`` names a known, documented deviation of the model (empty if none).
    """

    experiment: str
    quantity: str
    reference: str
    value: float
    unit: str
    lo: float
    hi: float
    tolerance: str
    source: str = 'paper'
    deviation: str = ''
    role: str = 'prediction'

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError('Check.role: one of %s, got %r' % (tuple(ROLES), self.role))

    @property
    def passed(self) -> bool:
        return bool(math.isfinite(self.value) and self.lo <= self.value <= self.hi)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ('experiment', 'quantity', 'reference', 'value',
                                            'unit', 'lo', 'hi', 'tolerance', 'source',
                                            'deviation', 'role')}
        d['passed'] = self.passed
        return d


@dataclass
class Section:
    """What the report shows of one experiment."""

    label: str
    title: str
    text: str
    figures: List[Tuple[str, bytes]] = field(default_factory=list)
    checks: List[Check] = field(default_factory=list)
    metrics: Dict[str, float] = field(default_factory=dict)
    bags: List[str] = field(default_factory=list)
    group: str = 'paper'   # 'paper': the paper's experiments; 'beyond': the world (issue 11)


@dataclass(frozen=True)
class Experiment:
    label: str
    title: str
    runs: Tuple[object, ...]
    analyse: Callable[[Dict[str, Run]], Section]


# ---- figures ----------------------------------------------------------------------------------


def _figure(rows=1, cols=1, size=(7.5, 3.6)):
    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def _png(fig) -> bytes:
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    return buf.getvalue()


def _axes(ax, xlabel, ylabel, legend=True):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize='small')


# ---- helpers ----------------------------------------------------------------------------------


def _stick_on(run: Run, above: float = 1550.0) -> float:
    """Graph time [s] at which the roll ESC first received a pulse above ``above`` us.

    The ESC's input is the pilot's CH1 as the receiver passes it on (in MANUAL), published
    every tick; it marks the stick change without depending on the radio frames' topic.
    """
    esc = run.esc('roll')
    t = first_time(esc['t'], esc['input_us'] > above)
    if t is None:
        raise BagError(f'{run.path}: the roll ESC never saw a pulse above {above:g} us')
    return t


def _since(t0: Optional[float], t: Optional[float]) -> float:
    return t - t0 if t is not None and t0 is not None else math.nan


def _ptp(t, y, t0, t1) -> float:
    sel = (t >= t0) & (t <= t1)
    return float(np.ptp(y[sel])) if sel.any() else math.nan


def curvature_threshold(params=None) -> float:
    """[1/m] path curvature at which a fin first reaches flat ground: sin(lean) / R."""
    params = params or default_params()
    return math.sin(touch_lean_angle(params)) / params.radius


def settle_time(t, y, target, band, t0) -> float:
    """Time after ``t0`` from which ``|y - target| <= band`` holds to the end (nan: never)."""
    sel = t >= t0
    t, y = t[sel], y[sel]
    outside = np.flatnonzero(np.abs(y - target) > band)
    if not outside.size:
        return 0.0
    last = outside[-1]
    if last + 1 >= t.size:
        return math.nan
    return float(t[last + 1] - t0)


# ---- Fig. 12 ----------------------------------------------------------------------------------

FIG12_RUNS = (GraphRun('fig12_16_fins', 'fig12_full_roll', 'water'),
              GraphRun('fig12_no_fins', 'fig12_full_roll', 'water',
                       ('dynamics.model.n_fins=0',)))


def _full_roll_metrics(run: Run, hold: float) -> dict:
    """Time to 0.4 m/s and the steady speed of a full-forward run held ``hold`` seconds."""
    state = run.state()
    t_on = _stick_on(run)
    t04 = _since(t_on, first_time(state['t'], state['speed'] >= 0.4))
    steady = window_mean(state['t'], state['speed'], t_on + hold - 4.0, t_on + hold - 0.5)
    return {'t_on': t_on, 'time_to_0_4': t04, 'steady_speed': steady}


def analyse_fig12(runs: Dict[str, Run]) -> Section:
    fins = _full_roll_metrics(runs['fig12_16_fins'], 20.0)
    bare = _full_roll_metrics(runs['fig12_no_fins'], 20.0)
    fig, axes = _figure()
    ax = axes[0, 0]
    for name, label, m in (('fig12_16_fins', '16 fins', fins), ('fig12_no_fins', 'no fins', bare)):
        s = runs[name].state()
        ax.plot(s['t'] - m['t_on'], s['speed'], label=label)
        if math.isfinite(m['time_to_0_4']):
            ax.plot([m['time_to_0_4']], [0.4], 'o', color=ax.lines[-1].get_color())
    ax.axhline(0.4, color='grey', ls='--', lw=0.8, label='0.4 m/s')
    ax.set_xlim(-1.0, 21.0)
    ax.set_title('Speed on water at full rolling-motor output')
    _axes(ax, 'time since full stick [s]', 'speed [m/s]')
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
                   [('Speed over time; dots: 0.4 m/s reached.', _png(fig))], checks, metrics)


# ---- Fig. 7 -----------------------------------------------------------------------------------

FIG7_RUNS = (ModelRun('fig7_zeta_0_02', roll_torque=TAU_L, duration=20.0),
             ModelRun('fig7_zeta_0', roll_torque=TAU_L, duration=20.0,
                      overrides={'zeta': 0.0}))


def analyse_fig7(runs: Dict[str, Run]) -> Section:
    damped, free = runs['fig7_zeta_0_02'].state(), runs['fig7_zeta_0'].state()
    fig, axes = _figure(3, 2, size=(8.0, 7.5))
    panels = (('x', 'x [m]'), ('x_dot', 'x_dot [m/s]'), ('theta', 'theta [rad]'),
              ('theta_dot', 'theta_dot [rad/s]'), ('alpha_s', 'alpha_s [rad]'),
              ('alpha_s_dot', 'alpha_s_dot [rad/s]'))
    for ax, (name, ylabel) in zip(axes.flat, panels):
        ax.plot(damped['t'], damped[name], label='zeta = 0.02 N m s')
        ax.plot(free['t'], free[name], label='zeta = 0', lw=0.9)
        _axes(ax, 'time [s]', ylabel, legend=name == 'x')
    t, th = damped['t'], damped['theta']
    decay = _ptp(t, th, 15.0, 20.0) / _ptp(t, th, 0.5, 5.0)
    theta_dot_end = float(np.max(np.abs(damped['theta_dot'][t >= 15.0])))
    larger = _ptp(free['t'], free['x_dot'], 0.5, 5.0) / _ptp(t, damped['x_dot'], 0.5, 5.0)
    distance_ratio = float(free['x'][-1] / damped['x'][-1])
    late = t >= 5.0
    fit = np.polyfit(t[late], damped['x'][late], 1)
    resid = damped['x'][late] - np.polyval(fit, t[late])
    r2 = 1.0 - float(np.sum(resid ** 2) / np.sum((damped['x'][late]
                                                   - damped['x'][late].mean()) ** 2))
    checks = [
        Check('Fig. 7', 'zeta 0.02: theta oscillation, last 5 s / first 5 s', 'decays',
              decay, '-', 0.0, 0.1, '< 0.1', deviation=ROTOR_SPIN_UP),
        Check('Fig. 7', 'zeta 0.02: peak |theta_dot| over 15..20 s', 'decays to zero',
              theta_dot_end, 'rad/s', 0.0, 0.05, '< 0.05 rad/s'),
        Check('Fig. 7', 'zeta 0: x_dot oscillation / zeta 0.02 (0.5..5 s)', 'larger',
              larger, '-', 1.0, INF, '> 1'),
        Check('Fig. 7', 'zeta 0: distance at 20 s / zeta 0.02', 'about the same',
              distance_ratio, '-', 0.9, 1.3,
              "0.9 .. 1.3 (the notes' sqrt(tau / (tau - zeta omega)): 10-30 %)"),
        Check('Fig. 7', 'zeta 0.02: x linear in t over 5..20 s (R^2)', 'nearly linear',
              r2, '-', 0.99, 1.0, '>= 0.99'),
    ]
    metrics = {'theta_decay_ratio': decay, 'x_dot_oscillation_ratio': larger,
               'distance_ratio_zeta0': distance_ratio, 'steady_speed':
               window_mean(t, damped['x_dot'], 15.0, 20.0)}
    text = ('The model alone, as the paper ran it: zero initial state on water, 16 fins, a '
            f'constant rolling torque tau_l = {TAU_L} N m on the shell, 20 s, with the '
            'shell-IDU damping zeta = 0.02 N m s and zeta = 0. Written as bags of '
            '<code>/ampsphere/state</code> (RobotState), like a recorded graph run.')
    return Section('Fig. 7', 'Fig. 7: zero-state response to tau_l = 0.4 N m', text,
                   [('Generalized coordinates and velocities (paper Fig. 7a-f).', _png(fig))],
                   checks, metrics)


# ---- Fig. 8 -----------------------------------------------------------------------------------

FIG8_VARIANTS = (('fig8_m_r_0_8', 'm_r x 0.8', {'m_r': 0.8 * M_R}),
                 ('fig8_m_r_1_2', 'm_r x 1.2', {'m_r': 1.2 * M_R}),
                 ('fig8_r_f_0', 'R_f x 0', {'r_f_scale': 0.0}),
                 ('fig8_r_f_0_5', 'R_f x 0.5', {'r_f_scale': 0.5}),
                 ('fig8_r_f_1_5', 'R_f x 1.5', {'r_f_scale': 1.5}))
FIG8_RUNS = (ModelRun('fig8_nominal', roll_torque=TAU_L, duration=20.0),) + tuple(
    ModelRun(name, roll_torque=TAU_L, duration=20.0, overrides=o) for name, _, o in FIG8_VARIANTS)


def analyse_fig8(runs: Dict[str, Run]) -> Section:
    def steady(name):
        s = runs[name].state()
        return window_mean(s['t'], s['x_dot'], 15.0, 20.0)

    v0 = steady('fig8_nominal')
    ratios = {name: steady(name) / v0 for name, _, _ in FIG8_VARIANTS}
    fig, axes = _figure(1, 2, size=(9.0, 3.6))
    for ax, names, title in ((axes[0, 0], FIG8_VARIANTS[:2], '(a) rotator mass m_r'),
                             (axes[0, 1], FIG8_VARIANTS[2:], '(b) frictional resistance R_f')):
        s = runs['fig8_nominal'].state()
        ax.plot(s['t'], s['x_dot'], label='nominal', color='k', lw=1.2)
        for name, label, _ in names:
            s = runs[name].state()
            ax.plot(s['t'], s['x_dot'], label=label, lw=0.9)
        ax.set_title(title)
        _axes(ax, 'time [s]', 'x_dot [m/s]')
    checks = [
        Check('Fig. 8', 'steady speed, 0.8 m_r / m_r', 'lower (less fin area immersed)',
              ratios['fig8_m_r_0_8'], '-', 0.0, 0.995, '< 0.995',
              deviation='the lighter robot floats higher and meets less drag: '
                        f'{ratios["fig8_m_r_0_8"] - 1.0:+.1%} (docs/model.md, Fig. 8a); the '
                        'Deviation map section tests it over the bounded coefficients'),
        Check('Fig. 8', 'steady speed, 1.2 m_r / m_r', 'no clear effect',
              ratios['fig8_m_r_1_2'], '-', 0.97, 1.03, '1 +-3 %',
              deviation='the heavier robot floats lower and meets more drag: '
                        f'{ratios["fig8_m_r_1_2"] - 1.0:+.1%} (docs/model.md, Fig. 8a)'),
    ] + [Check('Fig. 8', f'steady speed, {label} / R_f', 'no clear effect', ratios[name], '-',
               0.98, 1.02, '1 +-2 %') for name, label, _ in FIG8_VARIANTS[2:]]
    metrics = {'steady_speed_nominal': v0, **{f'ratio_{k}': v for k, v in ratios.items()}}
    text = ('The model alone (tau_l = 0.4 N m on water, 16 fins, zeta = 0.02, 20 s): the '
            'steady speed (mean x_dot over 15..20 s) for the rotator mass m_r scaled by 0.8 '
            'and 1.2, and for the frictional resistance of eq. 21-26 scaled by 0, 0.5 and 1.5.')
    return Section('Fig. 8', 'Fig. 8: steady speed against rotator mass and friction', text,
                   [('Speed over time for each variant.', _png(fig))], checks, metrics)


# ---- Fig. 10 ----------------------------------------------------------------------------------

FIG10_RUNS = (GraphRun('fig10_below_threshold', 'fig10_curve_gentle', 'land'),
              GraphRun('fig10_above_threshold', 'fig10_curve_tight', 'land'))


def _curvature(state) -> np.ndarray:
    """[1/m] path curvature |d(course)/dt| / |v| of the ground track (0 below 0.1 m/s)."""
    t = state['t']
    course = np.unwrap(np.arctan2(state['y_dot'], state['x_dot']))
    speed = np.hypot(state['x_dot'], state['y_dot'])
    rate = np.abs(np.gradient(course, t)) if t.size > 1 else np.zeros_like(t)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(speed > 0.1, rate / speed, 0.0)


def analyse_fig10(runs: Dict[str, Run]) -> Section:
    threshold = curvature_threshold()
    fig, axes = _figure(1, 2, size=(10.0, 4.2))
    traj, curv = axes[0, 0], axes[0, 1]
    results = {}
    for name, label in (('fig10_below_threshold', 'spin stick 0.2'),
                        ('fig10_above_threshold', 'spin stick 0.4')):
        s = runs[name].state()
        kappa = _curvature(s)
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
        curv.plot(s['t'] - _stick_on(runs[name]), kappa, color=line.get_color(), label=label)
    traj.plot([], [], '.', color='red', label='fins touch the ground')
    traj.set_aspect('equal', adjustable='datalim')
    traj.set_title('Trajectory on land (start at the origin, east)')
    _axes(traj, 'x (east) [m]', 'y (north) [m]')
    curv.axhline(threshold, color='red', ls='--', lw=0.8,
                 label=f'fin-contact threshold {threshold:.2f} 1/m')
    curv.set_title('Path curvature of the ground track')
    _axes(curv, 'time since full stick [s]', 'curvature [1/m]')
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
                     'curvature against the fin-contact threshold.', _png(fig))],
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
    land = _full_roll_metrics(runs['table1_land_top_speed'], 12.0)
    water = _full_roll_metrics(runs['fig12_16_fins'], 20.0)
    video_run, control_run = runs['table1_range_video'], runs['table1_range_control']
    t_video, d_video = _loss_distance(video_run, 'video_link_ok', lambda v: v < 0.5)
    t_lost, d_lost = _loss_distance(control_run, 'frames_lost_out_of_range', lambda v: v > 0)
    t_fs, d_fs = _loss_distance(control_run, 'failsafe', lambda v: v > 0.5, after=t_lost)
    cs = control_run.state()
    final_speed = float(np.max(np.abs(cs['speed'][cs['t'] >= cs['t'][-1] - 1.0])))
    endurance = runs['table1_endurance'].state()
    endurance_min = float(endurance['t'][-1] / 60.0)

    fig, axes = _figure(1, 2, size=(10.0, 3.6))
    ax = axes[0, 0]
    for name, label, m in (('table1_land_top_speed', 'ground', land),
                           ('fig12_16_fins', 'water (16 fins)', water)):
        s = runs[name].state()
        ax.plot(s['t'] - m['t_on'], s['speed'], label=label)
    ax.set_xlim(-1.0, 21.0)
    ax.set_title('Top speed at full rolling output')
    _axes(ax, 'time since full stick [s]', 'speed [m/s]')
    ax = axes[0, 1]
    ax.plot(endurance['t'] / 60.0, endurance['battery_voltage'], label='battery voltage')
    ax.set_title(f'Endurance: {ENDURANCE_DUTY:.0%} rolling output on water')
    _axes(ax, 'time [min]', 'battery voltage [V]')
    speeds_png = _png(fig)

    fig, axes = _figure(1, 2, size=(10.0, 3.6))
    legs = ((axes[0, 0], video_run, 'Leg 1: past the video range',
             ((t_video, d_video, 'video lost'),)),
            (axes[0, 1], control_run, 'Leg 2: past the control range',
             ((t_lost, d_lost, 'frames lost'), (t_fs, d_fs, 'failsafe'))))
    for ax, run, title, events in legs:
        st, state = run.receiver(), run.state()
        t0 = _stick_on(run)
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
        _axes(ax, 'time since full stick [s]', 'distance [m]')
    range_png = _png(fig)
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
              _since(t_lost, t_fs), 's', 0.0, 1.1, 'within failsafe_timeout 1 s + 0.1 s',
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

    fig, axes = _figure(1, 2, size=(10.0, 3.6))
    ax = axes[0, 0]
    ax.plot(s['t'] - t_step, s['speed'], label='speed')
    ax.plot(roll['t'] - t_step, roll['setpoint'], '--', label='setpoint')
    ax.axhspan(0.27, 0.33, color='green', alpha=0.1, label='+-0.03 m/s')
    ax.set_xlim(-3.0, 20.0)
    ax.set_title('Speed step on water (roll loop)')
    _axes(ax, 'time since step [s]', 'speed [m/s]')
    ax = axes[0, 1]
    ax.plot(h['t'] - t_turn, np.degrees(yaw), label='heading')
    ax.plot(spin['t'] - t_turn, np.degrees(spin['setpoint']), '--', label='setpoint')
    ax.axhspan(85.0, 95.0, color='green', alpha=0.1, label='+-5 deg')
    ax.set_xlim(-2.0, 10.0)
    ax.set_title('Heading step on land (spin loop)')
    _axes(ax, 'time since step [s]', 'heading (ENU yaw) [deg]')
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
                   [('Step responses through the graph.', _png(fig))], checks, metrics)


EXPERIMENTS: Sequence[Experiment] = (
    Experiment('Fig. 12', 'straight line on water, with and without fins', FIG12_RUNS,
               analyse_fig12),
    Experiment('Fig. 7', 'zero-state response of the model', FIG7_RUNS, analyse_fig7),
    Experiment('Fig. 8', 'steady speed against m_r and R_f (model)', FIG8_RUNS, analyse_fig8),
    Experiment('Fig. 10', 'curvilinear motion on land', FIG10_RUNS, analyse_fig10),
    Experiment('Table 1', 'speeds, endurance, range', TABLE1_RUNS, analyse_table1),
    Experiment('PID', 'speed and heading steps in AUTO', PID_RUNS, analyse_pid),
)


def unique_runs(experiments: Sequence[Experiment] = EXPERIMENTS) -> List[object]:
    """Every run the experiments need, once each, in order (graph runs share bring-ups)."""
    seen, runs = set(), []
    for exp in experiments:
        for run in exp.runs:
            if run.name not in seen:
                seen.add(run.name)
                runs.append(run)
    return runs
