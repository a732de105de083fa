"""Geometry of the immersed spherical cap (paper eq. 19-24, with erratum 2 and 3).

``h`` is the immersion: the height of the water line above the shell's lowest point,
``h = H_0 - z`` for heave ``z`` (eq. 19).
"""

import math

from scipy.optimize import brentq


def cap_volume(h: float, radius: float) -> float:
    """Volume [m^3] of a spherical cap of height h [m]: pi (R h^2 - h^3 / 3) (eq. 19)."""
    h = min(max(h, 0.0), 2.0 * radius)
    return math.pi * (radius * h * h - h ** 3 / 3.0)


def buoyancy(h: float, radius: float, rho_w: float, g: float) -> float:
    """Buoyancy F_b [N] = rho_w g pi (R h^2 - h^3 / 3) (eq. 19)."""
    return rho_w * g * cap_volume(h, radius)


def buoyancy_potential(h: float, radius: float, rho_w: float, g: float) -> float:
    """Potential V_b [J] of the buoyancy, corrected sign of eq. 33 (erratum 3).

    V_b = rho_w g pi (R h^3 / 3 - h^4 / 12), so that -dV_b/dz = +F_b with h = H_0 - z.
    Beyond full immersion (h > 2R) the force is constant and V_b grows linearly.
    """
    k = rho_w * g * math.pi
    if h <= 0.0:
        return 0.0
    if h <= 2.0 * radius:
        return k * (radius * h ** 3 / 3.0 - h ** 4 / 12.0)
    h2 = 2.0 * radius
    v2 = k * (radius * h2 ** 3 / 3.0 - h2 ** 4 / 12.0)
    return v2 + k * (4.0 / 3.0 * radius ** 3) * (h - h2)


def buoyancy_centre_depth(h: float, radius: float) -> float:
    """Depth [m] of the centre of buoyancy BELOW the sphere centre (erratum 2 of eq. 20).

    The centroid of a cap of height h lies 3 (2R - h)^2 / (4 (3R - h)) below the centre.
    """
    h = min(max(h, 1e-12), 2.0 * radius)
    return 3.0 * (2.0 * radius - h) ** 2 / (4.0 * (3.0 * radius - h))


def static_immersion(mass: float, radius: float, rho_w: float) -> float:
    """Immersion H_0 [m] at which the displaced water's mass equals ``mass`` [kg]."""
    full = rho_w * 4.0 / 3.0 * math.pi * radius ** 3
    if not 0.0 < mass < full:
        raise ValueError('mass %.4g kg cannot float on a shell of %.4g kg displacement'
                         % (mass, full))
    return brentq(lambda h: rho_w * cap_volume(h, radius) - mass, 0.0, 2.0 * radius,
                  xtol=1e-14, rtol=1e-14)


def wetted_area(h: float, radius: float) -> float:
    """Wetted surface S_w [m^2] = 2 pi R h (eq. 22)."""
    return 2.0 * math.pi * radius * min(max(h, 0.0), 2.0 * radius)


def waterline_length(h: float, radius: float) -> float:
    """Waterline length L_wl [m] = 2 sqrt(2 R h - h^2) (eq. 24)."""
    h = min(max(h, 0.0), 2.0 * radius)
    return 2.0 * math.sqrt(max(2.0 * radius * h - h * h, 0.0))


def frontal_area(h: float, radius: float) -> float:
    """Frontal (projected) area [m^2] of the immersed cap: a circular segment of height h."""
    h = min(max(h, 0.0), 2.0 * radius)
    d = radius - h
    return radius * radius * math.acos(d / radius) - d * math.sqrt(max(radius * radius - d * d,
                                                                         0.0))


def wetted_centroid_depth(h: float, radius: float) -> float:
    """Depth [m] below the centre of the wetted surface's centroid: R - h / 2.

    A spherical zone's area is uniform in height, so its centroid is at mid-height. It is
    the lever of the shell's skin forces (eq. 21) about the centre.
    """
    return radius - 0.5 * min(max(h, 0.0), 2.0 * radius)
