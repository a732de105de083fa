"""Beyond the paper: the amphibious world (issue 11) as runs, figures and checks.

Headless-model runs in the worlds of ``ampsphere_sim/worlds`` (docs/world.md), written as bags
of ``/ampsphere/state`` like the paper's model runs (:mod:`.model_runs`), and analysed from the
bags:

* **Beach landing** (``beach``): full throttle out of the water, up the 4.1 deg beach onto dry
  land, a pause, full astern back into the water. Speed, medium and immersion against x; time
  and electrical energy from the last moment afloat to the first on dry land.
* **Slope limit**: dry planes of 0 .. 12 deg, full throttle from rest; the steady speed
  against the slope beside the pendulum's static limit asin(m_r l_OA / (M R)).
* **Undulation** (``waves``): heave and pitch RMS at rest and at full throttle, with 16 fins and
  with none: do the fins "enhance its resistance to environment undulation" in the model?

The checks' references are the issue's targets and the physics the model must obey, not the
paper's numbers (the paper has none of this); their ``source`` says which.
"""

import math
from typing import Dict

from ampsphere_sim.model.params import default_params
from ampsphere_sim.world import ground_height, load_world, parse_world, water_elevation
import numpy as np

from .experiments import EXPERIMENTS
from .model_runs import ModelRun
from .sections import Check, Experiment, INF, label_axes, new_figure, Section, to_png
from .series import Run, window_mean

GROUP = 'beyond'
STATE = ('x', 'y', 'z', 'theta', 'phi', 'speed', 'medium', 'immersion_depth',
         'roll_motor_current', 'battery_voltage')
MEDIUM_LAND, MEDIUM_WATER, MEDIUM_SHORE = 0, 1, 2   # RobotState.MEDIUM_*


def _state(run: Run) -> Dict[str, np.ndarray]:
    return run.topic('state', STATE)


def pendulum_limit_deg(params=None) -> float:
    """Return the pendulum's static slope limit asin(m_r l_OA / (M R)) [deg] (world-notes)."""
    p = params or default_params()
    return math.degrees(math.asin(p.m_r * p.l_oa / (p.total_mass * p.radius)))


def electrical_energy(t, duty, voltage, current) -> float:
    """Energy [J] drawn by the roll motor, the integral of duty V_battery I_motor over t [s].

    The ESC puts duty x V_battery on the motor; with the motor current I the power taken from
    the battery is duty V I (the ESC's own losses aside). Trapezoidal rule.
    """
    if t.size < 2:
        return 0.0
    power = duty * voltage * current
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


# ---- Beach landing ------------------------------------------------------------------------

BEACH_FORWARD_S = 50.0    # [s] full throttle east (water, slope, about 5 m onto dry land)
BEACH_PAUSE_S = 10.0      # [s] neutral on land
BEACH_ASTERN_S = 50.0     # [s] full astern back into the water
BEACH_RUN = ModelRun('beach_landing_model', world='beach', rate=20.0,
                     duration=1.0 + BEACH_FORWARD_S + BEACH_PAUSE_S + BEACH_ASTERN_S,
                     duty_schedule=((0.0, 0.0), (1.0, 1.0), (1.0 + BEACH_FORWARD_S, 0.0),
                                    (1.0 + BEACH_FORWARD_S + BEACH_PAUSE_S, -1.0)))


def beach_metrics(state, run: ModelRun = BEACH_RUN) -> dict:
    """Landing metrics of a beach run: times [s], energy [J], reached x [m] (nan: not reached).

    ``t_afloat``: the last sample in MEDIUM_WATER before the first on dry land (MEDIUM_LAND);
    ``t_land``: that first land sample; ``t_back``: the first sample afloat again after it.
    """
    t, medium = state['t'], state['medium']
    land = np.flatnonzero(medium == MEDIUM_LAND)
    out = {'reached_land': 0.0, 'back_in_water': 0.0, 'time_water_to_land_s': math.nan,
           'energy_water_to_land_J': math.nan, 'x_max_m': float(np.max(state['x']))}
    if not land.size:
        return out
    i_land = int(land[0])
    afloat = np.flatnonzero(medium[:i_land] == MEDIUM_WATER)
    i_afloat = int(afloat[-1]) if afloat.size else 0
    sel = slice(i_afloat, i_land + 1)
    duty = np.array([run.duty_at(v) for v in t[sel]])
    out.update(reached_land=1.0, time_water_to_land_s=float(t[i_land] - t[i_afloat]),
               time_to_land_s=float(t[i_land] - t[0]),
               energy_water_to_land_J=electrical_energy(
                   t[sel], duty, state['battery_voltage'][sel], state['roll_motor_current'][sel]),
               x_afloat_m=float(state['x'][i_afloat]), x_land_m=float(state['x'][i_land]))
    back = np.flatnonzero(medium[i_land:] == MEDIUM_WATER)
    out['back_in_water'] = 1.0 if back.size else 0.0
    return out


def analyse_beach(runs: Dict[str, Run]) -> Section:
    s = _state(runs[BEACH_RUN.name])
    m = beach_metrics(s)
    world = load_world('beach')
    fig, axes = new_figure(4, 1, size=(8.0, 9.0))
    astern = s['t'] >= 1.0 + BEACH_FORWARD_S
    for ax, (name, label) in zip(axes[:, 0], (('speed', 'speed [m/s]'),
                                              ('medium', 'medium (0 land, 1 water, 2 shore)'),
                                              ('immersion_depth', 'immersion [m]'))):
        ax.plot(s['x'][~astern], s[name][~astern], label='ahead (east)', lw=1.0)
        ax.plot(s['x'][astern], s[name][astern], label='astern (west)', lw=1.0)
        label_axes(ax, 'x [m]', label, legend=name == 'speed')
    ax = axes[3, 0]
    xs = np.linspace(min(-10.0, float(s['x'].min())), max(12.0, float(s['x'].max())), 400)
    ax.fill_between(xs, -1.0, ground_height(world, xs, np.zeros_like(xs)), color='tan',
                    alpha=0.6, label='ground')
    ax.axhline(world.water.level, color='tab:blue', lw=0.8, label='water level')
    ax.plot(s['x'], s['z'], color='k', lw=1.0, label='shell centre z')
    ax.set_ylim(-1.0, 0.8)
    label_axes(ax, 'x [m]', 'z [m]')
    checks = [
        Check('Beach', 'reaches dry land at full throttle', 'yes', m['reached_land'], 'bool',
              1.0, 1.0, 'yes', source='issue 11 target'),
        Check('Beach', 'back into the water at full astern', 'yes', m['back_in_water'], 'bool',
              1.0, 1.0, 'yes', source='issue 11 target'),
        Check('Beach', 'time from afloat to dry land', 'finite', m['time_water_to_land_s'], 's',
              0.0, BEACH_FORWARD_S, f'<= {BEACH_FORWARD_S:g} s (the forward leg)',
              source='issue 11 target'),
    ]
    text = ('The headless model in the <code>beach</code> world (deep water 0.8 m, a 4.1 deg '
            'sandy slope from x = -6 m, waterline x = 5.2 m, dry land 0.2 m above the water '
            f'from x = 8 m): full ESC duty ahead for {BEACH_FORWARD_S:g} s, '
            f'{BEACH_PAUSE_S:g} s neutral, full astern for {BEACH_ASTERN_S:g} s. The medium is '
            'derived from the geometry each step: water (afloat), shore (afloat and touching '
            'the ground) or land. Time and energy are counted from the last moment afloat to '
            "the first on dry land; the energy is the roll motor's electrical input "
            '(duty x battery voltage x motor current).')
    return Section('Beach', 'Beach landing: out of the water and back', text,
                   [("Speed, derived medium and immersion against x; the robot's height over "
                     'the beach profile.', to_png(fig))], checks, m, group=GROUP)


# ---- Slope limit --------------------------------------------------------------------------

SLOPES_DEG = (0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0)
SLOPE_HOLD_S = 30.0    # [s] full throttle from rest; steady speed over the last 10 s


def slope_world(alpha_deg: float):
    """Build a dry plane rising toward +x at ``alpha_deg`` through the origin (100 m long)."""
    rise = 50.0 * math.tan(math.radians(alpha_deg))
    return parse_world({'ground': {'profile': [[-50.0, -rise], [50.0, rise]], 'friction': 0.8},
                        'start': {'x': 0.0}}, source=f'slope_{alpha_deg:g}deg',
                       name=f'slope_{alpha_deg:g}deg')


def _slope_name(alpha: float) -> str:
    return f'slope_{alpha:g}deg'.replace('.', '_')


SLOPE_RUNS = tuple(ModelRun(_slope_name(a), world=slope_world(a), roll_duty=1.0, rate=20.0,
                            duration=SLOPE_HOLD_S) for a in SLOPES_DEG)


def slope_limit(slopes, speeds) -> float:
    """Return the slope [deg] where the steady speed first falls to zero (linear between).

    inf if it climbs every slope sampled; the first slope if it climbs none.
    """
    slopes, speeds = np.asarray(slopes, float), np.asarray(speeds, float)
    below = np.flatnonzero(speeds <= 0.0)
    if not below.size:
        return INF
    i = int(below[0])
    if i == 0:
        return float(slopes[0])
    s0, s1, v0, v1 = slopes[i - 1], slopes[i], speeds[i - 1], speeds[i]
    return float(s0 + (s1 - s0) * v0 / (v0 - v1))


OVER_THE_TOP = 0.9 * math.pi  # [rad] a pendulum swing beyond this went over the top


def pendulum_over_the_top(theta) -> bool:
    """Return True if the pendulum angle series ``theta`` [rad] passed 0.9 pi (wrapped or not).

    A robot whose pendulum turns over does not climb, whatever its mean speed: the drive
    turns the pendulum instead of the shell (docs/model.md Section 5, slope limit).
    """
    theta = np.asarray(theta, float)
    return bool(theta.size) and float(np.max(np.abs(theta))) > OVER_THE_TOP


def analyse_slope(runs: Dict[str, Run]) -> Section:
    speeds, flipped = [], []
    fig, axes = new_figure(1, 2, size=(10.0, 3.8))
    for alpha in SLOPES_DEG:
        s = _state(runs[_slope_name(alpha)])
        over = pendulum_over_the_top(s['theta'])
        flipped += [alpha] if over else []
        speeds.append(0.0 if over else window_mean(s['t'], s['speed'], SLOPE_HOLD_S - 10.0,
                                                   SLOPE_HOLD_S))
        axes[0, 0].plot(s['t'], s['speed'], label=f'{alpha:g} deg', lw=0.9)
    label_axes(axes[0, 0], 'time [s]', 'speed [m/s]')
    axes[0, 0].set_title('Full throttle from rest on dry slopes')
    limit, pendulum = slope_limit(SLOPES_DEG, speeds), pendulum_limit_deg()
    ax = axes[0, 1]
    ax.plot(SLOPES_DEG, speeds, 'o-', label='steady speed (last 10 s)')
    ax.axhline(0.0, color='grey', lw=0.8)
    ax.axvline(pendulum, color='tab:red', ls='--', label=f'pendulum limit {pendulum:.1f} deg')
    if math.isfinite(limit):
        ax.axvline(limit, color='tab:green', ls=':', label=f'model limit {limit:.1f} deg')
    label_axes(ax, 'slope [deg]', 'steady speed [m/s]')
    ax.set_title('Steady speed against slope')
    at6 = speeds[SLOPES_DEG.index(6.0)]
    checks = [
        Check('Slope', 'steady speed at 6 deg, full throttle', '> 0 (climbs)', at6, 'm/s',
              1e-3, INF, '> 0', source='issue 11 target'),
        Check('Slope', "model's slope limit", f'<= pendulum limit {pendulum:.1f} deg', limit,
              'deg', 6.0, pendulum, f'6 .. {pendulum:.1f} deg',
              source='statics: M g R sin(alpha) <= m_r g l_OA'),
    ]
    metrics = {'slope_limit_deg': limit, 'pendulum_limit_deg': pendulum,
               'pendulum_over_the_top_runs': float(len(flipped)),
               **{f'steady_speed_{a:g}deg': v for a, v in zip(SLOPES_DEG, speeds)}}
    text = ('The headless model on dry planes of 0 to 12 deg (friction 0.8), 16 fins, full ESC '
            f'duty from rest for {SLOPE_HOLD_S:g} s: the steady speed is the mean over the last '
            "10 s. The model's slope limit is where that speed falls to zero (interpolated); "
            "the pendulum's static limit asin(m_r l_OA / (M R)) is the steepest slope on which "
            'any torque of the drive could hold the robot (the ballast horizontal). A run whose '
            'pendulum goes over the top does not climb (speed taken as 0): the start swings '
            'the pendulum, heavy with the roll rotor reflected through the gear, past the top '
            'on slopes the drive cannot climb'
            + (f' (here: {", ".join(f"{a:g}" for a in flipped)} deg).' if flipped else '.'))
    return Section('Slope', 'Slope limit: steady speed against slope at full throttle', text,
                   [('Left: speed over time per slope. Right: steady speed against slope, with '
                     "the model's and the pendulum's limits.", to_png(fig))], checks, metrics,
                   group=GROUP)


# ---- Undulation ---------------------------------------------------------------------------

WAVES_S = 60.0          # [s] per run; statistics over the last 40 s
WAVES_WINDOW = (20.0, WAVES_S)
WAVES_CASES = (('waves_rest_16_fins', 0.0, 16), ('waves_rest_no_fins', 0.0, 0),
               ('waves_full_16_fins', 1.0, 16), ('waves_full_no_fins', 1.0, 0))
WAVES_RUNS = tuple(ModelRun(name, world='waves', roll_duty=duty, rate=50.0, duration=WAVES_S,
                            overrides={'n_fins': fins}) for name, duty, fins in WAVES_CASES)


def heave_response(omega: float, params=None) -> float:
    """Return the model's own linear heave response |z / eta| [-] to waves of omega [rad/s].

    The floating robot's heave equation, linearised about its rest: (M + m_a) z'' =
    -k (z - eta) - c (z' - eta') with the waterplane stiffness k = rho g pi (2 R H_0 - H_0^2),
    the added mass m_a and the heave damping c of the parameters. With r = omega / omega_n,
    omega_n = sqrt(k / (M + m_a)), zeta = c / (2 sqrt(k (M + m_a))):
    |H| = sqrt(1 + (2 zeta r)^2) / sqrt((1 - r^2)^2 + (2 zeta r)^2).
    """
    from ampsphere_sim.model.simulator import Simulator
    p = params or default_params()
    derived = Simulator(p, medium='water').derived
    h0 = derived.h0
    stiffness = p.rho_w * p.g * math.pi * (2.0 * p.radius * h0 - h0 * h0)
    mass = p.total_mass + derived.m_add_v
    r = omega / math.sqrt(stiffness / mass)
    two_zeta_r = 2.0 * p.heave_damping / (2.0 * math.sqrt(stiffness * mass)) * r
    return math.sqrt(1.0 + two_zeta_r ** 2) / math.sqrt((1.0 - r * r) ** 2 + two_zeta_r ** 2)


def _rms(y) -> float:
    return float(np.sqrt(np.mean((y - np.mean(y)) ** 2))) if y.size else math.nan


def undulation_metrics(state, world) -> dict:
    """Heave, pitch (theta) and roll (phi) RMS [m, deg] over WAVES_WINDOW, and the surface's."""
    t = state['t']
    sel = (t >= WAVES_WINDOW[0]) & (t <= WAVES_WINDOW[1])
    surface = water_elevation(world, state['x'][sel], state['y'][sel], t[sel])
    return {'heave_rms_m': _rms(state['z'][sel]), 'surface_rms_m': _rms(surface),
            'pitch_rms_deg': math.degrees(_rms(state['theta'][sel])),
            'roll_rms_deg': math.degrees(_rms(state['phi'][sel]))}


def analyse_waves(runs: Dict[str, Run]) -> Section:
    world = load_world('waves')
    m = {name: undulation_metrics(_state(runs[name]), world) for name, _, _ in WAVES_CASES}
    fig, axes = new_figure(2, 2, size=(10.0, 6.0))
    for col, duty_name in enumerate(('rest', 'full')):
        for name, duty, fins in WAVES_CASES:
            if (duty > 0) != (duty_name == 'full'):
                continue
            s = _state(runs[name])
            label = f'{fins} fins'
            axes[0, col].plot(s['t'], s['z'], label=label, lw=0.9)
            axes[1, col].plot(s['t'], np.degrees(s['theta']), label=label, lw=0.9)
        axes[0, col].set_title('at rest' if duty_name == 'rest' else 'full throttle')
        label_axes(axes[0, col], 'time [s]', 'heave z [m]')
        label_axes(axes[1, col], 'time [s]', 'pitch theta [deg]')
    rest16 = m['waves_rest_16_fins']
    follows = rest16['heave_rms_m'] / rest16['surface_rms_m']
    linear = heave_response(world.water.waves.omega)
    ratio_rest = (m['waves_rest_16_fins']['pitch_rms_deg']
                  / m['waves_rest_no_fins']['pitch_rms_deg'])
    ratio_full = (m['waves_full_16_fins']['pitch_rms_deg']
                  / m['waves_full_no_fins']['pitch_rms_deg'])
    checks = [
        Check('Undulation', 'heave RMS / surface RMS at rest (16 fins)',
              f'{linear:.3f} (rides the waves)', follows, '-', 0.95 * linear, 1.05 * linear,
              '+-5 %', source="the model's own linear heave response |H(omega)|"),
        Check('Undulation', 'pitch RMS, 16 fins / no fins, at rest', '< 1 (fins resist '
              'undulation)', ratio_rest, '-', 0.0, 1.0, '< 1', source='paper claim (Sec. 1)'),
        Check('Undulation', 'pitch RMS, 16 fins / no fins, full throttle', '< 1 (fins resist '
              'undulation)', ratio_full, '-', 0.0, 1.0, '< 1', source='paper claim (Sec. 1)'),
    ]
    metrics = {f'{name}_{k}': v for name, d in m.items() for k, v in d.items()}
    metrics.update(heave_follow_ratio=follows, heave_linear_response=linear,
                   pitch_ratio_rest=ratio_rest,
                   pitch_ratio_full=ratio_full)
    text = ('The headless model in the <code>waves</code> world (a 3 m deep pond, regular waves '
            'H = 0.1 m, T = 2 s toward +x, wavelength 6.2 m), at rest and at full ESC duty '
            f'(heading into the waves), with 16 fins and without, {WAVES_S:g} s each; RMS over '
            f'{WAVES_WINDOW[0]:g}..{WAVES_WINDOW[1]:g} s about the mean. Heave is the shell '
            "centre's z, pitch the IDU's theta (the pendulum swing about the main axis), "
            "the surface the free surface at the robot's position.")
    return Section('Undulation', 'Undulation: heave and pitch in waves, fins against none', text,
                   [('Heave and pitch over time, at rest (left) and at full throttle (right).',
                     to_png(fig))], checks, metrics, group=GROUP)


BEYOND_EXPERIMENTS = (
    Experiment('Beach', 'beach landing (world beach)', (BEACH_RUN,), analyse_beach),
    Experiment('Slope', 'steady speed against slope', SLOPE_RUNS, analyse_slope),
    Experiment('Undulation', 'heave and pitch in waves, 16 fins and none', WAVES_RUNS,
               analyse_waves),
)
ALL_EXPERIMENTS = tuple(EXPERIMENTS) + BEYOND_EXPERIMENTS
