"""Fin geometry and the Healey lift/drag model of one fin strip (eq. 27-30).

Geometry (paper Section 2.2 calls the fins "subtriangular"; sizes are not given):

* ``n_fins / 2`` flat fins on each hemisphere, equally spaced in azimuth chi about the main
  axis, the second hemisphere's set offset by ``fin_stagger``.
* A fin stands radially on the shell like a paddle-wheel blade: its plane contains the main
  axis and the radial direction, so its normal is the azimuthal direction.
* Its base (length ``fin_base``) runs along the meridian, centred at ``fin_polar_angle``
  from the main axis; it rises ``fin_height`` radially. ``triangle``: the width shrinks
  linearly to an apex at the top; ``rectangle``: constant width.
* Each fin is cut into ``fin_levels`` radial strips; each strip has its own position,
  velocity relative to the water and wetted fraction (smoothed over its vertical extent).

Body frame of the shell: y along the main axis, a fin at azimuth chi points along
(sin(beta) sin(chi), +-cos(beta), sin(beta) cos(chi)); chi = pi is straight down at rest.
"""

from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class FinStrips:
    """Strips of all fins in the shell frame (arrays of length K = n_fins * fin_levels)."""

    position: np.ndarray   # (K, 3) [m] strip centroid relative to the shell centre
    normal: np.ndarray     # (K, 3) [-] unit normal of the fin plane
    tangent: np.ndarray    # (K, 3) [-] unit meridian tangent (width direction)
    area: np.ndarray       # (K,) [m^2] strip area
    radial: np.ndarray     # (K,) [m] radial extent of the strip
    width: np.ndarray      # (K,) [m] mean width of the strip
    fin_index: np.ndarray  # (K,) index of the fin each strip belongs to


def _width(s: np.ndarray, height: float, base: float, shape: str) -> np.ndarray:
    if shape == 'triangle':
        return base * (1.0 - s / height)
    return np.full_like(s, base)


def fin_area(params) -> float:
    """Area [m^2] of one fin."""
    if params.fin_shape == 'triangle':
        return 0.5 * params.fin_base * params.fin_height
    return params.fin_base * params.fin_height


def build_strips(params) -> FinStrips:
    """Cut every fin into radial strips (see the module docstring for the geometry)."""
    n_half = params.n_fins // 2
    levels = params.fin_levels
    R, h, b = params.radius, params.fin_height, params.fin_base
    beta = params.fin_polar_angle
    pos, nrm, tan, area, radial, width, index = [], [], [], [], [], [], []
    edges = np.linspace(0.0, h, levels + 1)
    for side, offset in ((1.0, 0.0), (-1.0, params.fin_stagger)):
        for k in range(n_half):
            chi = offset + 2.0 * math.pi * k / max(n_half, 1)
            e_r = np.array([math.sin(beta) * math.sin(chi), side * math.cos(beta),
                            math.sin(beta) * math.cos(chi)])
            e_t = np.array([math.cos(beta) * math.sin(chi), -side * math.sin(beta),
                            math.cos(beta) * math.cos(chi)])
            e_n = np.array([math.cos(chi), 0.0, -math.sin(chi)])
            fin = len(set(index)) if index else 0
            for j in range(levels):
                s = np.linspace(edges[j], edges[j + 1], 65)
                w = _width(s, h, b, params.fin_shape)
                a = float(np.trapezoid(w, s))
                s_bar = float(np.trapezoid(w * s, s) / a) if a > 0.0 else 0.5 * (s[0] + s[-1])
                pos.append((R + s_bar) * e_r)
                nrm.append(e_n)
                tan.append(e_t)
                area.append(a)
                radial.append(edges[j + 1] - edges[j])
                width.append(a / (edges[j + 1] - edges[j]) if h > 0.0 else 0.0)
                index.append(fin)
    if not pos:
        empty = np.zeros((0, 3))
        return FinStrips(empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros(0),
                         np.zeros(0, dtype=np.int64))
    return FinStrips(np.array(pos), np.array(nrm), np.array(tan), np.array(area),
                     np.array(radial), np.array(width), np.array(index, dtype=np.int64))


def fin_outline(params, samples: int = 41) -> np.ndarray:
    """Points of one fin's outline as (radius from centre, polar angle from the axis)."""
    R, h = params.radius, params.fin_height
    s = np.linspace(0.0, h, samples)
    w = _width(s, h, params.fin_base, params.fin_shape)
    r = np.hypot(R + s, 0.5 * w)
    da = np.arctan2(0.5 * w, R + s)
    return np.concatenate([np.stack([r, params.fin_polar_angle - da], axis=1),
                           np.stack([r, params.fin_polar_angle + da], axis=1)])


CONTACT_LEVELS = (0.25, 0.5, 0.75)  # fractions of the fin height of the edge contact points


def fin_contact_points(params) -> np.ndarray:
    """Points of every fin's outline that can touch the ground, shell frame, (P, 3) [m].

    Per fin: the apex and both edges at 1/4, 1/2 and 3/4 of the height (7 points); the base
    lies on the shell and touches only where the shell does. The fins are rigid parts of
    the shell: a point below the ground gets a penalty contact force (docs/model.md).
    """
    n_half = params.n_fins // 2
    R, h, b = params.radius, params.fin_height, params.fin_base
    if n_half == 0 or h <= 0.0:
        return np.zeros((0, 3))
    beta = params.fin_polar_angle
    pts = []
    for side, offset in ((1.0, 0.0), (-1.0, params.fin_stagger)):
        for k in range(n_half):
            chi = offset + 2.0 * math.pi * k / n_half
            e_r = np.array([math.sin(beta) * math.sin(chi), side * math.cos(beta),
                            math.sin(beta) * math.cos(chi)])
            e_t = np.array([math.cos(beta) * math.sin(chi), -side * math.sin(beta),
                            math.cos(beta) * math.cos(chi)])
            pts.append((R + h) * e_r + 0.5 * float(_width(np.array([h]), h, b,
                                                            params.fin_shape)[0]) * e_t)
            for frac in CONTACT_LEVELS:
                s = frac * h
                w = float(_width(np.array([s]), h, b, params.fin_shape)[0])
                pts.append((R + s) * e_r + 0.5 * w * e_t)
                pts.append((R + s) * e_r - 0.5 * w * e_t)
    return np.array(pts)


def touch_lean_angle(params) -> float:
    """Lean |phi| [rad] of the main axis at which a fin contact point first reaches flat ground.

    A fin point at radius r and polar angle beta from the (downward-tilted) axis end sweeps
    down to r sin(beta + phi) below the centre; the ground is R below it. The smallest
    asin(R / r) - beta over the contact points (:func:`fin_contact_points`) is the
    threshold (0: touches even when upright; inf: no fins).
    """
    pts = fin_contact_points(params)
    if not pts.size:
        return math.inf
    r = np.linalg.norm(pts, axis=1)
    beta = np.arccos(np.clip(np.abs(pts[:, 1]) / r, 0.0, 1.0))
    outside = r > params.radius
    if not np.any(outside):
        return math.inf
    margin = np.arcsin(params.radius / r[outside]) - beta[outside]
    return max(float(np.min(margin)), 0.0)


def healey_force(v: np.ndarray, normal: np.ndarray, area: np.ndarray, rho_w: float,
                 c_lmax: float, c_dmax: float) -> np.ndarray:
    """Hydrodynamic force [N] on fin strips moving at ``v`` (rows) through still water.

    Eq. 27-28: L = rho V^2 S C_Lmax sin(2 a_e) / 2, D = rho V^2 S C_Dmax (1 - cos 2 a_e) / 2,
    a_e the angle between the inflow (-v) and the fin plane, D along the inflow and L normal
    to it on the side the plate is pushed. Resolved in 3-D (eq. 29-30 is their planar form):
    F = -rho S [C_L V (v.n) n + (C_D - C_L) (v.n)^2 v / V], whose power F.v =
    -rho S C_D V (v.n)^2 is never positive (lift does no work).
    """
    speed = np.linalg.norm(v, axis=1)
    vn = np.einsum('ij,ij->i', v, normal)
    safe = np.where(speed > 0.0, speed, 1.0)
    return -rho_w * area[:, None] * (c_lmax * (speed * vn)[:, None] * normal
                                     + (c_dmax - c_lmax) * (vn * vn / safe)[:, None] * v)


def healey_planar(speed: float, alpha_e: float, fin_phase: float, area: float, rho_w: float,
                  c_lmax: float, c_dmax: float) -> tuple:
    """Eq. 27-30 as printed: (F_iX, F_iZ) from L, D, the attack angle and the fin phase."""
    q = 0.5 * rho_w * speed * speed * area
    lift = q * c_lmax * math.sin(2.0 * alpha_e)
    drag = q * c_dmax * (1.0 - math.cos(2.0 * alpha_e))
    fx = -lift * math.sin(fin_phase + alpha_e) + drag * math.cos(fin_phase + alpha_e)
    fz = lift * math.cos(fin_phase + alpha_e) + drag * math.sin(fin_phase + alpha_e)
    return fx, fz
