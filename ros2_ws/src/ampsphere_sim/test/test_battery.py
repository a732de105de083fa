"""The 24 V lithium pack: OCV curve, its compiled twin, the kernel's use, the endurance."""

from ampsphere_sim.endurance import endurance_hours, mission_draw
from ampsphere_sim.model import battery, default_params, kernel_forces, Simulator
from ampsphere_sim.model.layout import AUX_NAMES, S_CHARGE
import numpy as np
import pytest

V_FULL, V_EMPTY = 25.2, 21.0


def test_cell_table_is_a_6s_lithium_curve():
    """If the table is the chemistry's curve, then 6 cells span 21.0 V .. 25.2 V, increasing."""
    assert battery.CELL_OCV_TABLE[0] * battery.CELLS_6S == pytest.approx(V_EMPTY)
    assert battery.CELL_OCV_TABLE[-1] * battery.CELLS_6S == pytest.approx(V_FULL)
    assert battery.SOC_TABLE[0] == 0.0 and battery.SOC_TABLE[-1] == 1.0
    assert np.all(np.diff(battery.SOC_TABLE) > 0.0)
    assert np.all(np.diff(battery.CELL_OCV_TABLE) > 0.0)
    p = default_params()
    assert (p.battery_v_full, p.battery_v_empty) == (V_FULL, V_EMPTY)


def test_ocv_end_points_clip_and_monotonic():
    """If soc runs 0 -> 1 (and beyond), then the OCV rises strictly from empty to full."""
    assert battery.ocv(0.0, V_FULL, V_EMPTY) == pytest.approx(V_EMPTY, abs=1e-12)
    assert battery.ocv(1.0, V_FULL, V_EMPTY) == pytest.approx(V_FULL, abs=1e-12)
    assert battery.ocv(-0.3, V_FULL, V_EMPTY) == pytest.approx(V_EMPTY, abs=1e-12)
    assert battery.ocv(1.7, V_FULL, V_EMPTY) == pytest.approx(V_FULL, abs=1e-12)
    v = battery.ocv(np.linspace(0.0, 1.0, 4001), V_FULL, V_EMPTY)
    assert np.all(np.diff(v) > 0.0)


def test_ocv_is_not_a_straight_line():
    """If the curve is lithium's, then it leaves the chord: a knee near empty, a plateau."""
    soc = np.linspace(0.0, 1.0, 1001)
    chord = V_EMPTY + (V_FULL - V_EMPTY) * soc
    gap = battery.ocv(soc, V_FULL, V_EMPTY) - chord
    assert gap.max() > 0.5  # [V] the knee: 10 % left still reads 22.1 V, not 21.4 V
    slope = np.gradient(battery.ocv(soc, V_FULL, V_EMPTY), soc)
    assert slope[soc < 0.05].mean() > 3.0 * slope[(soc > 0.3) & (soc < 0.5)].mean()


def test_soc_at_inverts_ocv():
    """If a voltage is read back through soc_at, then the state of charge returns."""
    soc = np.linspace(0.0, 1.0, 201)
    np.testing.assert_allclose(battery.soc_at(battery.ocv(soc, V_FULL, V_EMPTY), V_FULL,
                                              V_EMPTY), soc, atol=1e-12)


def test_compiled_twin_equals_numpy_curve():
    """If the kernel's twin and the NumPy curve are evaluated alike, then they are equal."""
    soc = np.concatenate([np.linspace(-0.1, 1.1, 2401), battery.SOC_TABLE])
    ref = battery.ocv(soc, 24.9, 20.3)
    twin = np.array([battery.ocv_compiled(float(s), 24.9, 20.3) for s in soc])
    np.testing.assert_allclose(twin, ref, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize('backend', ['compiled', 'reference'])
@pytest.mark.parametrize('soc', [1.0, 0.62, 0.08])
def test_model_battery_voltage_follows_the_curve(soc, backend):
    """If charge has been drawn, then the model's terminal voltage is OCV(soc) - R i."""
    p = default_params()
    sim = Simulator(p, medium='water')
    sim._y[S_CHARGE] = (1.0 - soc) * p.battery_capacity * 3600.0
    sim.set_roll_voltage(20.0)  # at rest: the motor stalls at its current limit
    _, aux = sim.derivative(backend)
    i_batt = aux[AUX_NAMES.index('battery_current')]
    expected = battery.ocv(soc, p.battery_v_full, p.battery_v_empty) - p.battery_r_int * i_batt
    assert aux[AUX_NAMES.index('battery_voltage')] == pytest.approx(expected, abs=1e-12)
    assert i_batt > p.base_current  # the stalled motor draws from the pack
    ocv = kernel_forces.motors_battery(sim.state, sim._p, sim._u)[-1]
    assert ocv == pytest.approx(battery.ocv(soc, p.battery_v_full, p.battery_v_empty),
                                abs=1e-12)


@pytest.mark.slow
def test_typical_mission_endurance_is_about_an_hour():
    """If the typical mission's measured draw empties the pack, then it lasts about 1 h."""
    p = default_params()
    draw = mission_draw(p)
    assert draw['mean_current'] > p.base_current  # the motors add to the electronics
    for leg in draw['legs']:
        assert leg['distance'] > 10.0  # the legs really drive
    assert 0.9 < endurance_hours(p, draw) < 1.15
