"""Hydrodynamics of the shell: frictional resistance (eq. 21-26) and sphere drag.

The pressure resistance of the immersed cap uses the Morsi and Alexander (1972) sphere
drag correlation, the paper's reference [30]. The reference path calls the ``fluids``
package; :func:`morsi_alexander` is an equivalent closed form usable by the compiled kernel
and tested against ``fluids``.
"""

import math

from ampsphere_sim.model.geometry import waterline_length, wetted_area

LAMINAR_PLATE = 1.328  # [-] Blasius laminar flat-plate coefficient (eq. 25)


def reynolds(v_equ: float, length: float, nu: float) -> float:
    """Reynolds number Re = V_equ L_wl / nu (eq. 23)."""
    return abs(v_equ) * length / nu


def laminar_cf(re: float) -> float:
    """Flat-plate friction coefficient C_f = 1.328 Re^-1/2 (eq. 25)."""
    return LAMINAR_PLATE / math.sqrt(re) if re > 0.0 else math.inf


def frictional_resistance(v_equ: float, h: float, radius: float, rho_w: float,
                          nu: float, delta_cf: float = 0.0) -> float:
    """Frictional resistance R_f [N] of the immersed shell (eq. 21-26).

    R_f = (C_f + dC_f) rho_w V^2 S_w / 2 with S_w = 2 pi R h (eq. 22), L_wl of eq. 24 and
    C_f of eq. 25; with dC_f = 0 it is eq. 26, 1.328 pi sqrt(nu V^3 / L_wl) rho_w R h.
    """
    v = abs(v_equ)
    length = waterline_length(h, radius)
    if v == 0.0 or length == 0.0:
        return 0.0
    cf = laminar_cf(reynolds(v, length, nu)) + delta_cf
    return cf * 0.5 * rho_w * v * v * wetted_area(h, radius)


def morsi_alexander(re: float) -> float:
    """Smooth-sphere drag coefficient of Morsi and Alexander (1972), piecewise in Re.

    Same branches as ``fluids.drag.Morsi_Alexander``; valid to Re = 2e5 and extrapolated
    with its last branch beyond.
    """
    if re < 0.1:
        return 24.0 / re
    if re < 1.0:
        return 22.73 / re + 0.0903 / re ** 2 + 3.69
    if re < 10.0:
        return 29.1667 / re - 3.8889 / re ** 2 + 1.2220
    if re < 100.0:
        return 46.5 / re - 116.67 / re ** 2 + 0.6167
    if re < 1000.0:
        return 98.33 / re - 2778.0 / re ** 2 + 0.3644
    if re < 5000.0:
        return 148.62 / re - 4.75e4 / re ** 2 + 0.3570
    if re < 10000.0:
        return -490.546 / re + 57.87e4 / re ** 2 + 0.46
    return -1662.5 / re + 5.4167e6 / re ** 2 + 0.5191


def sphere_cd_reference(re: float) -> float:
    """Sphere drag coefficient from ``fluids`` (Morsi-Alexander), the reference path."""
    from fluids.drag import Morsi_Alexander
    return Morsi_Alexander(re)


def pressure_drag(speed: float, area: float, diameter: float, rho_w: float, nu: float,
                  cd_scale: float) -> float:
    """Pressure resistance R_pv [N] of the immersed cap at ``speed`` [m/s] (Section 3.3c).

    R_pv = c_d_scale C_D(Re) rho_w V^2 A / 2, with C_D of Morsi-Alexander at
    Re = V 2R / nu and A the frontal area of the immersed segment. The whole sphere drag
    is taken as pressure drag because skin friction is modelled separately from the
    shell's slip speed (the shell's surface does not move with its centre).
    """
    v = abs(speed)
    if v == 0.0 or area == 0.0:
        return 0.0
    re = v * diameter / nu
    return cd_scale * sphere_cd_reference(re) * 0.5 * rho_w * v * v * area
