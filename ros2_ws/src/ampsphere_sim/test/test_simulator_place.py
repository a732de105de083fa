"""Simulator.place: set coordinates in place, as simulation_interfaces' set_entity_state does."""

from ampsphere_sim.model import Simulator
import pytest


def test_place_moves_the_robot_and_keeps_time_battery_and_world():
    """If the robot is placed elsewhere, then time, charge and world stay; it goes on there."""
    sim = Simulator(medium='water')
    sim.set_roll_voltage(20.0)
    for _ in range(200):
        sim.step(0.001)
    before = sim.output().values
    sim.place({'x': 3.0, 'y': -1.0, 'psi': 0.5, 'x_dot': 0.0, 'y_dot': 0.0})
    after = sim.output().values
    assert (after['x'], after['y'], after['psi']) == (3.0, -1.0, 0.5)
    assert after['t'] == before['t'] and after['battery_soc'] == before['battery_soc']
    assert sim.world.name == 'calm_water'
    sim.step(0.001)
    assert sim.output().values['x'] == pytest.approx(3.0, abs=1e-3)
    with pytest.raises(ValueError):
        sim.place({'x': float('nan')})
    with pytest.raises(ValueError):
        sim.place({'nonsense': 1.0})
    assert sim.output().values['x'] == pytest.approx(3.0, abs=1e-3)  # nothing half-set
