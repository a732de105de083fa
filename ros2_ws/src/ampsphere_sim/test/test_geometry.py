"""Derived figures of the paper's parameters (physics checks of Section 3.3-3.4)."""

import math

from ampsphere_sim.model import geometry, hydro
from ampsphere_sim.model.kernel import morsi_alexander as ma_compiled
from ampsphere_sim.model.layout import derive
from ampsphere_sim.model.params import ModelParams
import numpy as np
import pytest
from scipy.integrate import quad

R = 0.175
RHO = 1000.0
NU = 1.139e-6


@pytest.mark.parametrize('factor, expected', [(1.0, 0.1164), (0.8, 0.1112), (1.2, 0.1215)])
def test_static_immersion(factor, expected):
    """If the rotator mass is scaled, then H_0 follows the cap-volume balance."""
    mass = 1.6 + 2.0 + 2.2 * factor
    assert geometry.static_immersion(mass, R, RHO) == pytest.approx(expected, abs=6e-5)


def test_waterline_reynolds_friction_and_wetted_area():
    """If H_0 = 0.1164 m, then L_wl, Re, R_f and S_w match eq. 22-26."""
    h0 = geometry.static_immersion(5.8, R, RHO)
    lwl = geometry.waterline_length(h0, R)
    assert lwl == pytest.approx(0.3298, abs=1e-4)
    assert hydro.reynolds(0.5, lwl, NU) == pytest.approx(1.45e5, rel=3e-3)
    assert hydro.reynolds(0.4, lwl, NU) == pytest.approx(1.16e5, rel=3e-3)
    assert hydro.frictional_resistance(0.4, h0, R, RHO, NU) == pytest.approx(0.0400, abs=1e-4)
    assert hydro.frictional_resistance(0.5, h0, R, RHO, NU) == pytest.approx(0.0559, abs=1e-4)
    assert geometry.wetted_area(h0, R) == pytest.approx(0.1280, abs=1e-4)
    # Eq. 26 closed form equals eq. 21-25 composed.
    closed = 1.328 * math.pi * math.sqrt(NU * 0.4 ** 3 / lwl) * RHO * R * h0
    assert hydro.frictional_resistance(0.4, h0, R, RHO, NU) == pytest.approx(closed, rel=1e-12)


def test_buoyancy_potential_sign_and_centre():
    """If z rises, then -dV_b/dz equals +F_b (erratum 3) and B lies below O (erratum 2)."""
    h0 = geometry.static_immersion(5.8, R, RHO)
    for z in (-0.05, 0.0, 0.03):
        eps = 1e-6
        dv = (geometry.buoyancy_potential(h0 - z - eps, R, RHO, 9.81)
              - geometry.buoyancy_potential(h0 - z + eps, R, RHO, 9.81)) / (2 * eps)
        assert -dv == pytest.approx(geometry.buoyancy(h0 - z, R, RHO, 9.81), rel=1e-6)
    h = h0
    # Volume centroid of the cap by integration: slices at height s above the bottom.
    vol = quad(lambda s: math.pi * (2 * R * s - s * s), 0, h)[0]
    mom = quad(lambda s: math.pi * (2 * R * s - s * s) * (R - s), 0, h)[0]
    assert geometry.buoyancy_centre_depth(h, R) == pytest.approx(mom / vol, rel=1e-9)
    assert geometry.buoyancy_centre_depth(h, R) > 0.0


@pytest.mark.parametrize('re', [0.05, 0.5, 5.0, 50.0, 500.0, 3e3, 7e3, 2e4, 1.16e5, 3e5])
def test_morsi_alexander_matches_fluids(re):
    """If the compiled C_D is evaluated, then it equals fluids' Morsi-Alexander."""
    assert ma_compiled(re) == pytest.approx(hydro.sphere_cd_reference(re), rel=1e-12)
    assert hydro.morsi_alexander(re) == pytest.approx(hydro.sphere_cd_reference(re), rel=1e-12)


def test_inertia_figures_of_section_3_4():
    """If the paper's inertias are used, then the implied sizes match the notes."""
    p = ModelParams()
    d = derive(p)
    assert d.l_r == pytest.approx(0.090, abs=1e-3)
    assert d.i_r_zz == pytest.approx(0.0060, abs=1e-4)
    assert d.l_p == pytest.approx(0.040, abs=1e-3)
    m_f = (2.0 / 3.0 * p.m_s * R ** 2 - p.i_s) / (5.0 / 6.0 * 8 * R ** 2)
    assert 2.0 / 3.0 * p.m_s * R ** 2 == pytest.approx(0.03267, abs=1e-5)
    assert m_f == pytest.approx(0.0091, abs=2e-4)
    assert p.m_r * p.g * p.l_oa == pytest.approx(1.727, abs=1e-3)


def test_frontal_area_of_cap():
    """If the cap is a half sphere, then its frontal area is a half disc."""
    assert geometry.frontal_area(R, R) == pytest.approx(math.pi * R * R / 2)
    h0 = geometry.static_immersion(5.8, R, RHO)
    assert geometry.frontal_area(h0, R) == pytest.approx(0.0280, abs=2e-4)
    assert np.isfinite(geometry.frontal_area(0.0, R))
