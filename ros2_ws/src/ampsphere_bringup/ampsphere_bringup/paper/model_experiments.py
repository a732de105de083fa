"""The paper's model-only experiments (Fig. 7 and Fig. 8): headless runs under a rolling torque."""

from typing import Dict

from ampsphere_sim.model.params import default_params
import numpy as np

from .metrics import peak_to_peak
from .model_runs import ModelRun
from .sections import Check, INF, label_axes, new_figure, Section, to_png
from .series import Run, window_mean

TAU_L = 0.4  # [N m] the paper's rolling torque of Fig. 7 and Fig. 8
M_R = default_params().m_r  # [kg] nominal rotator mass

ROTOR_SPIN_UP = ("the roll motor's rotor reflected through the 300:1 gear (J_m N^2 = 0.27 kg m^2, "
                 "8.8 x the shell) makes the 0.4 N m run a slow spin-up, steady only after "
                 "about 30 s: over 15..20 s theta still drifts towards its balance "
                 "(peak-to-peak), it does not oscillate (docs/model.md, Fig. 7)")


# ---- Fig. 7 -----------------------------------------------------------------------------------

FIG7_RUNS = (ModelRun('fig7_zeta_0_02', roll_torque=TAU_L, duration=20.0),
             ModelRun('fig7_zeta_0', roll_torque=TAU_L, duration=20.0,
                      overrides={'zeta': 0.0}))


def analyse_fig7(runs: Dict[str, Run]) -> Section:
    damped, free = runs['fig7_zeta_0_02'].state(), runs['fig7_zeta_0'].state()
    fig, axes = new_figure(3, 2, size=(8.0, 7.5))
    panels = (('x', 'x [m]'), ('x_dot', 'x_dot [m/s]'), ('theta', 'theta [rad]'),
              ('theta_dot', 'theta_dot [rad/s]'), ('alpha_s', 'alpha_s [rad]'),
              ('alpha_s_dot', 'alpha_s_dot [rad/s]'))
    for ax, (name, ylabel) in zip(axes.flat, panels):
        ax.plot(damped['t'], damped[name], label='zeta = 0.02 N m s')
        ax.plot(free['t'], free[name], label='zeta = 0', lw=0.9)
        label_axes(ax, 'time [s]', ylabel, legend=name == 'x')
    t, th = damped['t'], damped['theta']
    decay = peak_to_peak(t, th, 15.0, 20.0) / peak_to_peak(t, th, 0.5, 5.0)
    theta_dot_end = float(np.max(np.abs(damped['theta_dot'][t >= 15.0])))
    larger = (peak_to_peak(free['t'], free['x_dot'], 0.5, 5.0)
              / peak_to_peak(t, damped['x_dot'], 0.5, 5.0))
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
                   [('Generalized coordinates and velocities (paper Fig. 7a-f).', to_png(fig))],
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
    fig, axes = new_figure(1, 2, size=(9.0, 3.6))
    for ax, names, title in ((axes[0, 0], FIG8_VARIANTS[:2], '(a) rotator mass m_r'),
                             (axes[0, 1], FIG8_VARIANTS[2:], '(b) frictional resistance R_f')):
        s = runs['fig8_nominal'].state()
        ax.plot(s['t'], s['x_dot'], label='nominal', color='k', lw=1.2)
        for name, label, _ in names:
            s = runs[name].state()
            ax.plot(s['t'], s['x_dot'], label=label, lw=0.9)
        ax.set_title(title)
        label_axes(ax, 'time [s]', 'x_dot [m/s]')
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
                   [('Speed over time for each variant.', to_png(fig))], checks, metrics)
