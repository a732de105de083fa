"""State, input and packed-parameter layout shared by the reference and compiled models.

The generalised coordinates are the paper's eta = (x, y, z, phi, theta, psi, alpha_s,
alpha_r) (Section 3.1): world (ENU = the paper's U-XYZ) position of the shell centre, the
IDU's Euler angles R = R_z(psi) R_x(phi) R_y(theta), the shell angle relative to the IDU
about the main axis and the rotator angle about the IDU's Z axis.
"""

from dataclasses import dataclass
import math

from ampsphere_sim.model.fins import build_strips, fin_contact_points, FinStrips, touch_lean_angle
from ampsphere_sim.model.geometry import static_immersion
import numpy as np

COORDINATES = ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r')
N_Q = 8
# State vector: q (8), q_dot (8), charge drawn from the battery, the shell-ground stiction
# bristle's deflection z (world frame, 3; docs/model.md Section 3, friction), the fins' one
# (z_f, world frame, 3: one bristle for the fin points in contact, anchored at their
# normal-force centroid), energy accumulators.
S_CHARGE = 16
S_STICK = 17
S_FIN_STICK = 20
ENERGY_TERMS = ('work_roll_motor', 'work_spin_motor', 'diss_internal', 'diss_pressure',
                'diss_friction', 'diss_traction', 'diss_fins', 'diss_heave', 'diss_yaw_water',
                'diss_ground_slip', 'diss_rolling', 'diss_pivot', 'work_fluid',
                'work_contact_spring', 'diss_contact', 'work_stick_spring', 'work_robots',
                'diss_motor_no_load')
S_ENERGY = 23
N_STATE = S_ENERGY + len(ENERGY_TERMS)
E_INDEX = {name: i for i, name in enumerate(ENERGY_TERMS)}

# Derived media (Output 'medium'): floating, on the ground, or both.
MEDIUM_LAND = 0
MEDIUM_WATER = 1
MEDIUM_SHORE = 2
MEDIA = {'land': MEDIUM_LAND, 'water': MEDIUM_WATER, 'shore': MEDIUM_SHORE}
MEDIUM_NAMES = {v: k for k, v in MEDIA.items()}

# Inputs: per motor a mode (0 torque, 1 voltage) and a value; power switch; servo current;
# an external wrench on the shell (world frame: force [N] at the centre, torque [N m] about it),
# which other robots' shells exert in a shared world (model/fleet.py; zero for one robot).
U_MODE_L, U_VAL_L, U_MODE_R, U_VAL_R, U_POWER, U_SERVO_I = range(6)
U_EXT = 6
N_INPUT = 12
MODE_TORQUE = 0.0
MODE_VOLTAGE = 1.0

AUX_NAMES = ('roll_torque', 'spin_torque', 'roll_motor_current', 'spin_motor_current',
             'battery_current', 'battery_voltage', 'normal_force', 'immersion',
             'fin_force_x', 'fin_torque_y', 'fin_wet_area', 'pressure_drag',
             'fin_contact_force')
N_AUX = len(AUX_NAMES)
A_INDEX = {name: i for i, name in enumerate(AUX_NAMES)}

PACKED = ('radius', 'm_s', 'm_p', 'm_r', 'l_oa', 'i_s', 'i_p_xx', 'i_p_yy', 'i_r_xx',
          'i_r_zz', 'zeta', 'zeta_r', 'g', 'rho_w', 'nu', 'h0', 'm_add_h', 'm_add_v',
          'heave_damping', 'yaw_damping_water', 'r_f_scale', 'friction_paper', 'r_f_paper',
          'v_eps', 'c_traction', 'c_d_scale', 'c_lmax', 'c_dmax', 'mu_ground', 'c_rr',
          'pivot_radius', 'v_creep', 'omega_creep',
          'roll_k_t', 'roll_gear', 'roll_r_w', 'roll_i_max', 'roll_eff',
          'spin_k_t', 'spin_gear', 'spin_r_w', 'spin_i_max', 'spin_eff',
          'battery_v_full', 'battery_v_empty', 'battery_charge', 'battery_r_int',
          'base_current', 'pivot_creep', 'contact_stiffness', 'contact_damping',
          'fin_reach', 'stick_stiffness', 'stick_damping',
          'roll_j_m', 'roll_i_0', 'spin_j_m', 'spin_i_0')
PI = {name: i for i, name in enumerate(PACKED)}


@dataclass(frozen=True)
class Derived:
    """Quantities that follow from the parameters (Section 3.4 and 4.1)."""

    h0: float             # [m] static immersion H_0 (cap volume = total mass / rho_w)
    i_p_xx: float         # [kg m^2] platform I_pXX = I_pZZ = m_p (4 R^2 + l_p^2) / 12
    i_r_xx: float         # [kg m^2] rotator I_rXX = I_rYY
    i_r_zz: float         # [kg m^2] rotator I_rZZ = m_r l_r^2 / 3 = 4/3 I_rYY
    l_p: float            # [m] platform section from I_pYY = m_p l_p^2 / 6
    l_r: float            # [m] rotator cube side from I_rYY = m_r l_r^2 / 4
    m_add_h: float        # [kg] horizontal added mass
    m_add_v: float        # [kg] vertical added mass
    strips: FinStrips     # fin strips in the shell frame
    touch_lean: float     # [rad] lean of the main axis at which a fin reaches the ground
    fin_points: np.ndarray  # (P, 3) [m] fin outline contact points in the shell frame
    fin_reach: float      # [m] largest distance of a fin contact point from the centre


def derive(params) -> Derived:
    """Compute the derived quantities of ``params``."""
    h0 = static_immersion(params.total_mass, params.radius, params.rho_w)
    points = fin_contact_points(params)
    reach = float(np.max(np.linalg.norm(points, axis=1))) if points.size else 0.0
    l_p = math.sqrt(6.0 * params.i_p_yy / params.m_p)
    l_r = math.sqrt(4.0 * params.i_r_yy / params.m_r)
    i_p_xx = params.m_p * (4.0 * params.radius ** 2 + l_p ** 2) / 12.0
    i_r_zz = params.m_r * l_r ** 2 / 3.0
    return Derived(h0=h0, i_p_xx=i_p_xx, i_r_xx=params.i_r_yy, i_r_zz=i_r_zz, l_p=l_p,
                   l_r=l_r, m_add_h=params.added_mass_h * params.total_mass,
                   m_add_v=params.added_mass_v * params.total_mass,
                   strips=build_strips(params), touch_lean=touch_lean_angle(params),
                   fin_points=points, fin_reach=reach)


def pack(params, derived: Derived) -> np.ndarray:
    """Pack parameters and derived values into the float array the kernels read."""
    values = params.to_dict()
    values.update(i_p_xx=derived.i_p_xx, i_r_xx=derived.i_r_xx, i_r_zz=derived.i_r_zz,
                  h0=derived.h0, m_add_h=derived.m_add_h, m_add_v=derived.m_add_v,
                  friction_paper=1.0 if params.friction_model == 'paper' else 0.0,
                  battery_charge=params.battery_capacity * 3600.0,
                  fin_reach=derived.fin_reach)
    return np.array([float(values[name]) for name in PACKED], dtype=np.float64)
