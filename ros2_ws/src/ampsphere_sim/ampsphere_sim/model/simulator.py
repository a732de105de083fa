"""The robot simulator: state, inputs and ``step(dt)``.

``Simulator`` holds the state of :mod:`layout` and advances it with fixed-step RK4
(default at most 1 ms per substep), through the compiled kernel or, with
``backend='reference'``, the NumPy reference model. Inputs per motor are either a shaft
torque (the paper's simulation, Section 4.1) or a terminal voltage through the motor
model (what the ESC delivers); a power switch sets both motors to 0 V / 0 N m.
"""

import logging
import math

from ampsphere_sim.model import kernel
from ampsphere_sim.model.dynamics import (
    derived_medium,
    mechanical_energy,
    reference_rhs,
    rest_height,
)
from ampsphere_sim.model.integrator import rk4_step_t, substeps
from ampsphere_sim.model.layout import (
    A_INDEX,
    AUX_NAMES,
    COORDINATES,
    derive,
    ENERGY_TERMS,
    MEDIUM_NAMES,
    MODE_TORQUE,
    MODE_VOLTAGE,
    N_AUX,
    N_INPUT,
    N_STATE,
    pack,
    S_CHARGE,
    S_ENERGY,
    S_FIN_STICK,
    S_STICK,
    U_MODE_L,
    U_MODE_R,
    U_POWER,
    U_SERVO_I,
    U_VAL_L,
    U_VAL_R,
)
from ampsphere_sim.model.motors import MotorConstants, PanServo
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.world import load_world, MEDIUM_WORLDS, Start, World
from ampsphere_sim.world.compiled import pack_world
import numpy as np

LOG = logging.getLogger(__name__)

OUTPUT_COLUMNS = (('t',) + COORDINATES + tuple(c + '_dot' for c in COORDINATES)
                  + ('speed', 'roll_torque', 'spin_torque', 'battery_voltage', 'medium',
                     'fins_touch_ground', 'roll_motor_current', 'spin_motor_current',
                     'battery_current', 'battery_soc', 'camera_pan', 'immersion_depth',
                     'normal_force', 'fin_force_x', 'fin_torque_y'))
BACKENDS = ('compiled', 'reference')


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError('%s: must be finite, got %r' % (name, value))
    return value


def _warn_flip(params: ModelParams) -> None:
    """Warn when the roll drive's torque limit exceeds what the pendulum can hold."""
    limit = MotorConstants.from_params(params, 'roll').torque_limit
    hold = params.m_r * params.g * params.l_oa
    if limit >= hold:
        LOG.warning("roll_i_max: the roll torque limit %.3g N m exceeds the pendulum's "
                    'm_r g l_OA = %.3g N m; full throttle can flip the pendulum over', limit, hold)


def _medium_world(medium: str) -> World:
    if medium not in MEDIUM_WORLDS:
        raise ValueError('medium: must be one of %s, got %r' % (tuple(MEDIUM_WORLDS), medium))
    return load_world(MEDIUM_WORLDS[medium])


class Output:
    """One output sample (SI units, angles in radians, generalised coordinates unwrapped).

    Built cheaply from copies of the state and auxiliary vectors; ``values`` (a dict keyed
    by OUTPUT_COLUMNS) is computed on first access.
    """

    __slots__ = ('_t', '_y', '_aux', '_medium', '_touch', '_pan', '_capacity', '_values')

    def __init__(self, t, y, aux, medium, touch, pan, capacity):
        self._t = t
        self._y = y
        self._aux = aux
        self._medium = medium
        self._touch = touch
        self._pan = pan
        self._capacity = capacity
        self._values = None

    @property
    def values(self) -> dict:
        """All columns of OUTPUT_COLUMNS as a dict."""
        if self._values is None:
            y = self._y
            v = {'t': self._t}
            for i, name in enumerate(COORDINATES):
                v[name] = float(y[i])
                v[name + '_dot'] = float(y[8 + i])
            aux = dict(zip(AUX_NAMES, self._aux.tolist()))
            v['speed'] = float(y[8] * math.cos(y[5]) + y[9] * math.sin(y[5]))
            v.update(roll_torque=aux['roll_torque'], spin_torque=aux['spin_torque'],
                     battery_voltage=aux['battery_voltage'], medium=self._medium,
                     fins_touch_ground=self._touch,
                     roll_motor_current=aux['roll_motor_current'],
                     spin_motor_current=aux['spin_motor_current'],
                     battery_current=aux['battery_current'],
                     battery_soc=max(0.0, 1.0 - float(y[S_CHARGE]) / self._capacity),
                     camera_pan=self._pan, immersion_depth=aux['immersion'],
                     normal_force=aux['normal_force'], fin_force_x=aux['fin_force_x'],
                     fin_torque_y=aux['fin_torque_y'])
            self._values = v
        return self._values

    def __getitem__(self, key):
        return self.values[key]


class Simulator:
    """Simulate the amphibious spherical robot in a world (ground, water, waves, current).

    ``world`` (a :class:`~ampsphere_sim.world.World`) wins over ``medium``; ``medium='land'``
    or ``'water'`` names the worlds ``flat_land`` / ``calm_water`` (``MEDIUM_WORLDS``).
    """

    def __init__(self, params: ModelParams | None = None, medium: str = 'water',
                 max_step: float = 1e-3, backend: str = 'compiled', world: World | None = None,
                 start: Start | None = None):
        if backend not in BACKENDS:
            raise ValueError('backend: must be one of %s, got %r' % (BACKENDS, backend))
        if not (math.isfinite(max_step) and max_step > 0.0):
            raise ValueError('max_step: must be > 0 s, got %r' % max_step)
        self.params = default_params() if params is None else params
        self.derived = derive(self.params)
        _warn_flip(self.params)
        self.backend = backend
        self.max_step = float(max_step)
        self._p = pack(self.params, self.derived)
        self._fins = kernel.fin_table(self.derived.strips)
        self._pts = np.ascontiguousarray(self.derived.fin_points, dtype=float)
        self._u = np.zeros(N_INPUT)
        self._u[U_POWER] = 1.0
        self._aux = np.zeros(N_AUX)
        self._servo = PanServo(self.params.servo_slew, self.params.servo_limit)
        self.t = 0.0
        self.start = start    # None: the world's start (a fleet gives each robot its own)
        if world is None:
            world = _medium_world(medium)
        self._set_world(world)
        self.reset()

    def _set_world(self, world: World) -> None:
        self.world = world
        self._wf, self._hf = pack_world(world)

    # ----------------------------------------------------------------- state
    def reset(self, state: dict | None = None) -> None:
        """Rest at the world's start (or at named coordinates/velocities), full battery.

        Unnamed x, y and psi come from ``start`` (default ``world.start``); an unnamed z is
        the static equilibrium there (resting on the ground or floating, whichever holds).
        """
        self.t = 0.0
        self._y = np.zeros(N_STATE)
        start = self.start or self.world.start
        self._y[0], self._y[1], self._y[5] = start.x, start.y, math.radians(start.yaw_deg)
        names = COORDINATES + tuple(c + '_dot' for c in COORDINATES)
        for name, value in (state or {}).items():
            if name not in names:
                raise ValueError('state: unknown coordinate %r' % name)
            self._y[names.index(name)] = _finite(name, value)
        if 'z' not in (state or {}):
            self._y[2] = self.rest_height(self._y[0], self._y[1])
        self._energy0 = self.mechanical_energy()
        self._refresh_aux()

    def rest_height(self, x: float, y: float) -> float:
        """Return the static equilibrium z [m] at (x, y): on the ground, floating or both."""
        return rest_height(self.params, self.derived, self.world, x, y)

    @property
    def medium(self) -> str:
        """Derived medium: 'water' (floating), 'land' (on the ground) or 'shore' (both)."""
        return MEDIUM_NAMES[derived_medium(self._aux)]

    def set_medium(self, medium: str) -> None:
        """Switch to the world of 'land' or 'water' (flat_land / calm_water) in place."""
        self.set_world(_medium_world(medium))

    def set_world(self, world: World) -> None:
        """Move the robot into ``world`` at its present (x, y), at rest height, heave stopped."""
        self._set_world(world)
        self._y[2] = self.rest_height(self._y[0], self._y[1])
        self._y[10] = 0.0
        self._y[S_STICK:S_FIN_STICK + 3] = 0.0  # the bristles (shell, fins) stick anew
        LOG.info('world changed to %s', world.name)
        self._energy0 = self.mechanical_energy() - self._energy_terms_sum()
        self._refresh_aux()

    def place(self, values: dict) -> None:
        """Set named coordinates / velocities in place (time, battery and world kept).

        The energy bookkeeping restarts from the new state, as after :meth:`set_world`.
        """
        names = COORDINATES + tuple(c + '_dot' for c in COORDINATES)
        checked = {}
        for name, value in values.items():
            if name not in names:
                raise ValueError('state: unknown coordinate %r' % name)
            checked[names.index(name)] = _finite(name, value)
        for index, value in checked.items():
            self._y[index] = value
        self._y[S_STICK:S_FIN_STICK + 3] = 0.0  # the bristles (shell, fins) stick anew
        self._energy0 = self.mechanical_energy() - self._energy_terms_sum()
        self._refresh_aux()

    @property
    def state(self) -> np.ndarray:
        """Copy of the full state vector (layout.N_STATE)."""
        return self._y.copy()

    @property
    def q(self) -> np.ndarray:
        """Generalised coordinates (x, y, z, phi, theta, psi, alpha_s, alpha_r)."""
        return self._y[0:8].copy()

    @property
    def qd(self) -> np.ndarray:
        """Generalised velocities."""
        return self._y[8:16].copy()

    # ---------------------------------------------------------------- inputs
    def set_roll_torque(self, torque: float) -> None:
        """Torque mode for the rolling motor: tau_l [N m] on the shell (reaction on IDU)."""
        self._u[U_MODE_L] = MODE_TORQUE
        self._u[U_VAL_L] = _finite('roll_torque', torque)
        self._refresh_aux()

    def set_roll_voltage(self, voltage: float) -> None:
        """Voltage mode for the rolling motor: terminal voltage [V] (clipped to the supply)."""
        self._u[U_MODE_L] = MODE_VOLTAGE
        self._u[U_VAL_L] = _finite('roll_voltage', voltage)
        self._refresh_aux()

    def set_spin_torque(self, torque: float) -> None:
        """Torque mode for the spinning motor: tau_r [N m] on the rotator."""
        self._u[U_MODE_R] = MODE_TORQUE
        self._u[U_VAL_R] = _finite('spin_torque', torque)
        self._refresh_aux()

    def set_spin_voltage(self, voltage: float) -> None:
        """Voltage mode for the spinning motor: terminal voltage [V]."""
        self._u[U_MODE_R] = MODE_VOLTAGE
        self._u[U_VAL_R] = _finite('spin_voltage', voltage)
        self._refresh_aux()

    def set_power(self, on: bool) -> None:
        """Wireless power switch: off gives 0 V (voltage mode) or 0 N m (torque mode)."""
        on = bool(on)
        if on != (self._u[U_POWER] > 0.5):
            LOG.info('power %s', 'on' if on else 'off')
        self._u[U_POWER] = 1.0 if on else 0.0
        if hasattr(self, '_y'):
            self._refresh_aux()

    def set_camera_pan(self, angle: float) -> None:
        """Camera pan servo set point [rad]."""
        self._servo.command(_finite('camera_pan', angle))

    # ------------------------------------------------------------- stepping
    def step(self, dt: float) -> Output:
        """Advance by dt [s] (RK4 substeps <= max_step); return the new output sample.

        dt == 0 returns the current output; dt < 0 or non-finite raises ValueError.
        """
        dt = _finite('dt', dt)
        n, h = self._begin_step(dt)
        if n:
            if self.backend == 'compiled':
                kernel.rk4_advance(self._y, self.t, h, n, self._p, self._fins, self._pts,
                                   self._u, self._wf, self._hf, self._aux)
                self.t += dt
            else:
                t0 = self.t
                for k in range(n):
                    self._y = rk4_step_t(self._reference_f, t0 + k * h, self._y, h)
                self.t += dt
                self._refresh_aux()
            self._check_finite()
        return self.output()

    def _begin_step(self, dt: float) -> tuple:
        """Split a checked dt [s] into (n, h) substeps and move the servo by dt."""
        n, h = substeps(dt, self.max_step)
        if n:
            moving = self._servo.step(dt)
            self._u[U_SERVO_I] = self.params.servo_current if moving else 0.0
        return n, h

    def _check_finite(self) -> None:
        if not math.isfinite(float(self._y.sum())):
            raise FloatingPointError('simulation diverged at t = %.6g s' % self.t)

    def _reference_f(self, t: float, y: np.ndarray) -> np.ndarray:
        return reference_rhs(y, t, self.params, self.derived, self._u, self.world)[0]

    def derivative(self, backend: str | None = None) -> tuple:
        """Return (dy, aux) of the current state with the given backend."""
        backend = backend or self.backend
        if backend == 'reference':
            return reference_rhs(self._y, self.t, self.params, self.derived, self._u,
                                 self.world)
        dy = np.zeros(N_STATE)
        aux = np.zeros(N_AUX)
        kernel.rhs(self._y, self.t, self._p, self._fins, self._pts, self._u, self._wf,
                   self._hf, dy, aux)
        return dy, aux

    def _refresh_aux(self) -> None:
        self._aux = self.derivative()[1]

    # ------------------------------------------------------------- outputs
    def mechanical_energy(self) -> float:
        """Kinetic plus potential energy [J] of the current state."""
        return mechanical_energy(self._y, self.params, self.derived, self.world)

    def _energy_terms_sum(self) -> float:
        return float(np.sum(self._y[S_ENERGY:]))

    def energy_balance(self) -> dict:
        """Energy bookkeeping [J] since reset: motor work, dissipation per term, residual."""
        terms = {k: float(self._y[S_ENERGY + i]) for i, k in enumerate(ENERGY_TERMS)}
        gained = self.mechanical_energy() - self._energy0
        terms['mechanical_gain'] = gained
        terms['residual'] = self._energy_terms_sum() - gained
        return terms

    @property
    def fins_touch_ground(self) -> bool:
        """True while a fin outline point is pressed into the ground (contact force > 0)."""
        return bool(self._aux[A_INDEX['fin_contact_force']] > 0.0)

    def output(self) -> Output:
        """Return the current output sample (see OUTPUT_COLUMNS)."""
        return Output(self.t, self._y.copy(), self._aux.copy(), self.medium,
                      self.fins_touch_ground, self._servo.angle,
                      self.params.battery_capacity * 3600.0)


def simulate(params: ModelParams | None = None, medium: str = 'water', duration: float = 10.0,
             rate: float = 100.0, roll_torque: float | None = None,
             roll_voltage: float | None = None, spin_torque: float | None = None,
             spin_voltage: float | None = None, max_step: float = 1e-3,
             backend: str = 'compiled', initial: dict | None = None,
             world: World | None = None) -> dict:
    """Run a constant-input scenario in-process; return {column: numpy array}.

    Torque and voltage inputs are exclusive per motor (neither: 0 N m). Samples are taken
    at t = 0, 1/rate, ... up to ``duration`` [s].
    """
    for motor, torque, volt in (('roll', roll_torque, roll_voltage),
                                ('spin', spin_torque, spin_voltage)):
        if torque is not None and volt is not None:
            raise ValueError('%s: give either a torque or a voltage, not both' % motor)
    if not (math.isfinite(duration) and duration >= 0.0):
        raise ValueError('duration: must be >= 0 s, got %r' % duration)
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError('rate: must be > 0 Hz, got %r' % rate)
    sim = Simulator(params, medium=medium, max_step=max_step, backend=backend, world=world)
    sim.reset(initial)
    if roll_voltage is not None:
        sim.set_roll_voltage(roll_voltage)
    else:
        sim.set_roll_torque(roll_torque or 0.0)
    if spin_voltage is not None:
        sim.set_spin_voltage(spin_voltage)
    else:
        sim.set_spin_torque(spin_torque or 0.0)
    n = int(math.floor(duration * rate + 1e-9))
    rows = [sim.output().values]
    for k in range(1, n + 1):
        sim.step(k / rate - sim.t)
        rows.append(sim.output().values)
    out = {c: np.array([r[c] for r in rows]) for c in OUTPUT_COLUMNS}
    out['energy_balance'] = sim.energy_balance()
    return out
