"""One validated parameter set for the robot model.

Every field carries its unit and a one-line description (``field.metadata``); the defaults
are the paper's values (Section 4.1, Table 1) where the paper gives one, and the calibrated
or documented choices of ``docs/model.md`` where it does not. The shipped default file
``defaults.yaml`` (next to this module) is the calibration's output and overrides the
dataclass defaults when loaded with :func:`load_params`.

Impossible values fail at construction with :class:`ParameterError` (a ``ValueError``)
whose one-line message names the parameter.
"""

from dataclasses import dataclass, field, fields, replace
import math
from pathlib import Path
from typing import Any, Mapping

import yaml

DEFAULTS_PATH = Path(__file__).with_name('defaults.yaml')

FRICTION_MODELS = ('slip', 'paper')
FIN_SHAPES = ('triangle', 'rectangle')


class ParameterError(ValueError):
    """An impossible or unknown model parameter; the message names it."""


def _p(default, unit, doc):
    return field(default=default, metadata={'unit': unit, 'doc': doc})


@dataclass(frozen=True)
class ModelParams:
    """Physical and empirical parameters of the robot (SI units, angles in radians)."""

    # Bodies (paper Section 3.4 and 4.1).
    radius: float = _p(0.175, 'm', 'shell radius R (diameter 350 mm)')
    m_s: float = _p(1.6, 'kg', 'shell with its fins')
    m_p: float = _p(2.0, 'kg', 'IDU platform (bar of length 2R on the main axis)')
    m_r: float = _p(2.2, 'kg', 'rotator (ballast)')
    l_oa: float = _p(0.08, 'm', 'main axis to rotator centre of mass, l_OA')
    i_s: float = _p(0.0308, 'kg m^2', 'shell inertia I_sYY (= I_sXX = I_sZZ, eq. 32)')
    i_p_yy: float = _p(0.00053, 'kg m^2', 'platform inertia about the main axis I_pYY')
    i_r_yy: float = _p(0.0045, 'kg m^2', 'rotator inertia I_rYY (= I_rXX, hollow cube)')
    zeta: float = _p(0.02, 'N m s', 'viscous damping between shell and IDU (eq. 41)')
    zeta_r: float = _p(0.001, 'N m s', 'viscous damping of the rotator bearing')
    g: float = _p(9.81, 'm/s^2', 'gravitational acceleration')
    # Water (Section 3.3).
    rho_w: float = _p(1000.0, 'kg/m^3', 'water density')
    nu: float = _p(1.139e-6, 'm^2/s', 'kinematic viscosity of water at 15 C')
    added_mass_h: float = _p(0.5, '-', 'horizontal added mass / displaced mass at rest')
    added_mass_v: float = _p(0.5, '-', 'vertical (heave) added mass / displaced mass')
    heave_damping: float = _p(35.0, 'N s/m', 'linear heave (wave radiation) damping')
    yaw_damping_water: float = _p(0.005, 'N m s', 'linear skin yaw damping of the shell')
    friction_model: str = _p('slip', '-',
                             "'slip': eq. 26 from the shell's slip speed; 'paper': constant R_f")
    r_f_scale: float = _p(1.0, '-', 'factor on the frictional resistance of eq. 21-26 only')
    r_f_paper: float = _p(0.04, 'N', "paper's constant R_f (V_equ = 0.4 m/s)")
    v_eps: float = _p(0.01, 'm/s', "regularising slip speed of the 'paper' friction")
    c_traction: float = _p(0.08, '-', 'shell-traction coefficient beyond eq. 26 (calibrated)')
    c_d_scale: float = _p(0.6, '-', 'factor on the Morsi-Alexander sphere C_D (calibrated)')
    # Fins (eq. 27-30).
    n_fins: int = _p(16, '-', 'total fin count, even, split equally between hemispheres')
    fin_shape: str = _p('triangle', '-', "'triangle' (apex out) or 'rectangle'")
    fin_height: float = _p(0.06, 'm', 'radial height of a fin above the shell')
    fin_base: float = _p(0.08, 'm', 'fin base length along the meridian')
    fin_polar_angle: float = _p(math.radians(40.0), 'rad',
                                'polar angle of the fin centre from the main axis')
    fin_stagger: float = _p(math.pi / 8.0, 'rad',
                            'azimuth offset of the second hemisphere fins')
    fin_levels: int = _p(2, '-', 'radial strips per fin (each with its own velocity)')
    c_lmax: float = _p(0.92, '-', 'fin maximum lift coefficient C_Lmax (eq. 27)')
    c_dmax: float = _p(1.12, '-', 'fin maximum drag coefficient C_Dmax (eq. 28)')
    # Ground.
    mu_ground: float = _p(0.8, '-', 'unused by the model: the world file sets the friction')
    c_rr: float = _p(0.03, '-', 'rolling-resistance coefficient (lever c_rr * R)')
    pivot_radius: float = _p(0.001, 'm', 'effective pivot-friction radius r_p (torque mu N r_p)')
    v_creep: float = _p(0.05, 'm/s', 'unused: the fins stick (their bristle); kept for old files')
    omega_creep: float = _p(0.05, 'rad/s', 'creep rate regularising rolling resistance')
    pivot_creep: float = _p(0.005, 'rad/s',
                            'creep yaw rate regularising pivot friction (static-like below it)')
    contact_stiffness: float = _p(1.0e5, 'N/m',
                                  'penalty stiffness of a shell or fin contact (sinkage N/k); '
                                  '> 0, RK4 at 1 ms stable to about 3e6')
    contact_damping: float = _p(1000.0, 'N s/m',
                                'penalty damping of a contact (0.66 of critical for 5.8 kg); '
                                '>= 0')
    stick_stiffness: float = _p(1.0e5, 'N/m',
                                'tangential stiffness of the shell-ground stiction bristle '
                                '(pre-slip deflection mu N / k); > 0')
    stick_damping: float = _p(300.0, 'N s/m',
                              'damping of the stiction bristle (Kelvin-Voigt; relaxation '
                              'rate k / c in slip); > 0')
    # Rolling motor: a 37 mm 24 V brushed spur gearmotor (10 000 rpm, 3 A stall class) on a
    # 150:1 gearbox and a 2:1 final pair (300:1), current-limited by its ESC so that its
    # torque stays below the pendulum's m_r g l_OA (docs/model.md Section 5).
    roll_k_t: float = _p(0.0235, 'N m/A', 'roll motor torque / back-EMF constant (motor side)')
    roll_gear: float = _p(300.0, '-', 'roll reduction ratio, motor to main axis')
    roll_r_w: float = _p(8.0, 'ohm', 'roll motor winding resistance')
    roll_i_max: float = _p(0.46, 'A', 'roll ESC current limit (sets the torque limit)')
    roll_eff: float = _p(0.49, '-', 'roll gear train efficiency')
    roll_j_m: float = _p(3.0e-6, 'kg m^2',
                         'roll motor rotor inertia (motor side; J_m N^2 on alpha_s); >= 0')
    roll_i_0: float = _p(0.10, 'A',
                         'roll motor no-load current at 24 V (speed-proportional loss); >= 0')
    # Spinning motor: a separate, faster motor driving the rotator as a reaction wheel
    # (no-load 60 rad/s at 24 V, 0.48 N m at the current limit; docs/model.md Section 5).
    spin_k_t: float = _p(0.0200, 'N m/A', 'spin motor torque / back-EMF constant (motor side)')
    spin_gear: float = _p(20.0, '-', 'spin gearbox ratio')
    spin_r_w: float = _p(6.0, 'ohm', 'spin motor winding resistance')
    spin_i_max: float = _p(1.5, 'A', 'spin ESC current limit')
    spin_eff: float = _p(0.8, '-', 'spin gearbox efficiency')
    spin_j_m: float = _p(3.0e-6, 'kg m^2',
                         'spin motor rotor inertia (motor side; J_m N^2 on alpha_r); >= 0')
    spin_i_0: float = _p(0.10, 'A',
                         'spin motor no-load current at 24 V (speed-proportional loss); >= 0')
    # Battery (6S lithium, OCV from the chemistry's curve, model/battery.py) and electronics.
    battery_v_full: float = _p(25.2, 'V', 'open-circuit voltage when full (6 x 4.20 V)')
    battery_v_empty: float = _p(21.0, 'V', 'open-circuit voltage when empty (6 x 3.50 V)')
    battery_capacity: float = _p(0.45, 'A h', 'usable capacity (full to empty)')
    battery_r_int: float = _p(0.15, 'ohm', 'internal resistance of the pack and its wiring')
    base_current: float = _p(0.35, 'A', 'receiver, camera, video link and BEC draw')
    # Camera pan servo.
    servo_slew: float = _p(5.236, 'rad/s', 'servo slew rate (60 deg in 0.2 s)')
    servo_limit: float = _p(1.5708, 'rad', 'servo travel each side of centre')
    servo_current: float = _p(0.10, 'A', 'servo current while moving')

    def __post_init__(self):
        _validate(self)

    def with_overrides(self, overrides: Mapping[str, Any]) -> 'ModelParams':
        """Return a copy with the named fields replaced (values parsed and validated)."""
        return replace(self, **_coerce_all(overrides))

    def to_dict(self) -> dict:
        """Return the parameters as a plain dict (field name -> value)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def total_mass(self) -> float:
        """Mass of the three bodies m_s + m_p + m_r [kg]."""
        return self.m_s + self.m_p + self.m_r


_FIELDS = {f.name: f for f in fields(ModelParams)}
_INT_FIELDS = ('n_fins', 'fin_levels')
_STR_FIELDS = {'friction_model': FRICTION_MODELS, 'fin_shape': FIN_SHAPES}

_POSITIVE = ('radius', 'm_s', 'm_p', 'm_r', 'i_s', 'i_p_yy', 'i_r_yy', 'g', 'rho_w', 'nu',
             'roll_k_t', 'roll_gear', 'roll_r_w', 'roll_i_max', 'spin_k_t', 'spin_gear',
             'spin_r_w', 'spin_i_max', 'battery_capacity', 'servo_slew', 'servo_limit',
             'v_eps', 'v_creep', 'omega_creep', 'pivot_creep', 'fin_base',
             'contact_stiffness', 'stick_stiffness', 'stick_damping')
_NON_NEGATIVE = ('l_oa', 'zeta', 'zeta_r', 'added_mass_h', 'added_mass_v', 'heave_damping',
                 'yaw_damping_water', 'r_f_scale', 'r_f_paper', 'c_traction', 'c_d_scale',
                 'fin_height', 'c_lmax', 'c_dmax', 'mu_ground', 'c_rr', 'pivot_radius',
                 'battery_r_int', 'base_current', 'servo_current', 'fin_stagger',
                 'contact_damping', 'roll_j_m', 'roll_i_0', 'spin_j_m', 'spin_i_0')


def parameter_names() -> tuple:
    """Names of all parameters, in declaration order."""
    return tuple(_FIELDS)


def parameter_doc(name: str) -> str:
    """Return '<unit>: <description>' of a parameter."""
    f = _FIELDS[name]
    return '[%s] %s' % (f.metadata['unit'], f.metadata['doc'])


def parameter_range(name: str) -> tuple:
    """Return ``(low, high)`` of a numeric parameter's valid range, as ``_validate`` checks.

    A bound is ``(value, closed)``: ``(0.0, False)`` means > 0, ``(0.0, True)`` >= 0; an
    unbounded side is ``(-inf, True)`` / ``(inf, True)``. Cross-checks between parameters
    (l_oa < radius, battery_v_empty < battery_v_full, total mass) are not ranges and are
    left to ``ModelParams`` itself. String and integer parameters raise ParameterError.

    >>> parameter_range('c_traction'), parameter_range('roll_eff')
    (((0.0, True), (inf, True)), ((0.0, False), (1.0, True)))
    """
    if name not in _FIELDS:
        raise ParameterError('unknown parameter %r' % name)
    if name in _STR_FIELDS or name in _INT_FIELDS:
        raise ParameterError('%s: not a real-valued parameter' % name)
    low, high = (-math.inf, True), (math.inf, True)
    if name in _POSITIVE:
        low = (0.0, False)
    elif name in _NON_NEGATIVE:
        low = (0.0, True)
    if name in ('roll_eff', 'spin_eff'):
        low, high = (0.0, False), (1.0, True)
    elif name == 'fin_polar_angle':
        low, high = (0.0, False), (math.pi / 2, False)
    elif name == 'battery_v_empty':
        low = (0.0, False)
    return low, high


def _coerce(name: str, value: Any) -> Any:
    """Parse one value (YAML or command-line text) into the field's type."""
    if name not in _FIELDS:
        raise ParameterError('unknown parameter %r' % name)
    if name in _STR_FIELDS:
        return str(value).strip()
    if isinstance(value, bool):
        raise ParameterError('%s: expected a number, got %r' % (name, value))
    if name in _INT_FIELDS:
        try:
            as_float = float(value)
        except (TypeError, ValueError):
            raise ParameterError('%s: expected an integer, got %r' % (name, value)) from None
        if not math.isfinite(as_float) or as_float != int(as_float):
            raise ParameterError('%s: expected an integer, got %r' % (name, value))
        return int(as_float)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError('%s: expected a number, got %r' % (name, value)) from None


def _coerce_all(overrides: Mapping[str, Any]) -> dict:
    return {k: _coerce(k, v) for k, v in overrides.items()}


def _validate(p: ModelParams) -> None:
    """Check every field; raise ParameterError naming the first bad one."""
    for name, f in _FIELDS.items():
        value = getattr(p, name)
        if name in _STR_FIELDS:
            if value not in _STR_FIELDS[name]:
                raise ParameterError('%s: must be one of %s, got %r'
                                     % (name, ', '.join(_STR_FIELDS[name]), value))
            continue
        if name in _INT_FIELDS:
            if isinstance(value, bool) or not float(value).is_integer():
                raise ParameterError('%s: must be an integer, got %r' % (name, value))
            continue
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError('%s: must be a finite number, got %r' % (name, value))
    for name in _POSITIVE:
        if getattr(p, name) <= 0.0:
            raise ParameterError('%s: must be > 0 [%s], got %r'
                                 % (name, _FIELDS[name].metadata['unit'], getattr(p, name)))
    for name in _NON_NEGATIVE:
        if getattr(p, name) < 0.0:
            raise ParameterError('%s: must be >= 0 [%s], got %r'
                                 % (name, _FIELDS[name].metadata['unit'], getattr(p, name)))
    if p.n_fins < 0:
        raise ParameterError('n_fins: must be >= 0, got %r' % p.n_fins)
    if p.n_fins % 2:
        raise ParameterError('n_fins: total fin count must be even (two hemispheres), got %r'
                             % p.n_fins)
    if p.fin_levels < 1:
        raise ParameterError('fin_levels: must be >= 1, got %r' % p.fin_levels)
    if p.l_oa >= p.radius:
        raise ParameterError('l_oa: must be < radius (%.4g m), got %r' % (p.radius, p.l_oa))
    if not 0.0 < p.fin_polar_angle < math.pi / 2:
        raise ParameterError('fin_polar_angle: must lie in (0, pi/2) rad, got %r'
                             % p.fin_polar_angle)
    if p.fin_base / p.radius >= 2.0 * min(p.fin_polar_angle, math.pi / 2 - p.fin_polar_angle) \
            + 1e-12 and p.n_fins > 0:
        raise ParameterError('fin_base: fin would cross the axis or the equator, got %r'
                             % p.fin_base)
    for prefix in ('roll', 'spin'):
        i_0, r_w = getattr(p, prefix + '_i_0'), getattr(p, prefix + '_r_w')
        if i_0 * r_w >= 0.5 * 24.0:  # motors.NO_LOAD_VOLTAGE (not imported: no cycle)
            raise ParameterError('%s_i_0: must be < half the stall current at 24 V (%.4g A), '
                                 'got %r' % (prefix, 12.0 / r_w, i_0))
        eff = getattr(p, prefix + '_eff')
        if not 0.0 < eff <= 1.0:
            raise ParameterError('%s_eff: must lie in (0, 1], got %r' % (prefix, eff))
    if p.battery_v_empty <= 0.0 or p.battery_v_empty >= p.battery_v_full:
        raise ParameterError('battery_v_empty: must lie in (0, battery_v_full), got %r'
                             % p.battery_v_empty)
    try:
        sphere_mass = p.rho_w * 4.0 / 3.0 * math.pi * p.radius ** 3
    except OverflowError:
        raise ParameterError('radius: %r m overflows the shell volume' % p.radius) from None
    if p.total_mass >= sphere_mass:
        raise ParameterError('m_r: total mass %.3g kg would sink the shell (max %.3g kg)'
                             % (p.total_mass, sphere_mass))


def params_from_mapping(data: Mapping[str, Any], base: ModelParams | None = None) -> ModelParams:
    """Build parameters from a mapping (e.g. parsed YAML), on top of ``base``."""
    if not isinstance(data, Mapping):
        raise ParameterError('parameters: expected a mapping of name: value')
    base = ModelParams() if base is None else base
    return base.with_overrides(data)


def load_params(path: str | Path | None = None, base: ModelParams | None = None) -> ModelParams:
    """Load parameters from a YAML file (default: the shipped ``defaults.yaml``).

    The file holds ``name: value`` pairs, optionally under a top-level ``model:`` key.
    Missing names keep the value of ``base`` (or the dataclass default).
    """
    path = DEFAULTS_PATH if path is None else Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise ParameterError('params file %s: %s' % (path, exc.strerror)) from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ParameterError('params file %s: invalid YAML (%s)'
                             % (path, str(exc).splitlines()[0])) from None
    if isinstance(data, Mapping) and 'model' in data and isinstance(data['model'], Mapping):
        data = data['model']
    return params_from_mapping(data, base)


def default_params() -> ModelParams:
    """Return the shipped default parameters (calibrated, from ``defaults.yaml``)."""
    if DEFAULTS_PATH.exists():
        return load_params(DEFAULTS_PATH)
    return ModelParams()


def parse_assignment(text: str) -> tuple:
    """Parse ``NAME=VALUE`` into ``(name, value)``; the value is type-checked."""
    if '=' not in text:
        raise ParameterError('--set: expected NAME=VALUE, got %r' % text)
    name, value = text.split('=', 1)
    name = name.strip()
    return name, _coerce(name, value.strip())


def dump_params(params: ModelParams, header: str = '') -> str:
    """Return YAML text of all parameters with their units as comments."""
    lines = ['# ' + line for line in header.splitlines()] if header else []
    lines.append('model:')
    for name, f in _FIELDS.items():
        value = getattr(params, name)
        if isinstance(value, str):
            text = "'%s'" % value
        elif name in _INT_FIELDS:
            text = '%d' % value
        else:
            text = repr(float(value))
        lines.append('  %s: %s  # [%s] %s' % (name, text, f.metadata['unit'], f.metadata['doc']))
    return '\n'.join(lines) + '\n'
