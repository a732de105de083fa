"""A typical mission's battery draw, measured on the model (what sizes the battery).

The paper gives "about 1 h" of endurance on its 24 V lithium battery (Table 1) and nothing
else. The pack's capacity here is what a typical mission's measured mean draw needs for one
hour (docs/model.md, Section 5). The typical mission is a patrol of the kind the shipped
missions fly, on water and on land: full throttle, cruising at 70 % and 60 %, curves with the
spin motor, and stops (camera and video link on throughout). Each leg is driven as the graph's
ESCs drive the motors: every 10 ms duty x the battery's terminal voltage, the duty slewing at
most full scale in 0.5 s (``esc.yaml``).

``python -m ampsphere_sim.endurance`` prints the measured draw and the capacity it implies.
"""

import argparse
import math
import sys

from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import Simulator

ESC_SLEW = 0.5  # [s] the ESC's slew time from neutral to full duty (esc.yaml)
ESC_PERIOD = 0.01  # [s] one ESC output period
# Legs: (medium, [(duration [s], roll duty, spin duty), ...]); duties in [-1, 1].
TYPICAL_MISSION = (
    ('water', ((20.0, 1.0, 0.0),     # cross the pond at full throttle
               (30.0, 0.7, 0.0),     # cruise
               (4.0, 0.7, 0.4),      # curve
               (6.0, 0.7, 0.0),
               (3.0, 0.7, -0.4),     # curve back
               (20.0, 0.7, 0.0),
               (17.0, 0.0, 0.0))),   # stop and look (camera, video link)
    ('land', ((15.0, 1.0, 0.0),
               (20.0, 0.6, 0.0),
               (4.0, 0.6, 0.4),
               (10.0, 0.6, 0.0),
               (4.0, 0.6, -0.4),
               (10.0, 0.6, 0.0),
               (17.0, 0.0, 0.0))),
)


def _slew(duty: float, target: float) -> float:
    step = ESC_PERIOD / ESC_SLEW
    return min(duty + step, max(duty - step, target))


def fly_leg(params: ModelParams, medium: str, segments) -> dict:
    """Fly one leg through ESC-like drives; return its duration [s] and charge drawn [A s]."""
    sim = Simulator(params, medium=medium)
    out = sim.output()
    roll = spin = 0.0
    t_end = 0.0
    for duration, roll_target, spin_target in segments:
        t_end += duration
        while sim.t < t_end - 1e-9:
            roll = _slew(roll, roll_target)
            spin = _slew(spin, spin_target)
            sim.set_roll_voltage(roll * out['battery_voltage'])
            sim.set_spin_voltage(spin * out['battery_voltage'])
            out = sim.step(ESC_PERIOD)
    charge = (1.0 - out['battery_soc']) * params.battery_capacity * 3600.0
    return {'medium': medium, 'duration': sim.t, 'charge': charge,
            'mean_current': charge / sim.t, 'distance': math.hypot(out['x'], out['y'])}


def mission_draw(params: ModelParams | None = None, mission=TYPICAL_MISSION) -> dict:
    """Fly ``mission``; return its legs, total duration [s], charge [A s] and mean draw [A]."""
    params = default_params() if params is None else params
    legs = [fly_leg(params, medium, segments) for medium, segments in mission]
    duration = sum(leg['duration'] for leg in legs)
    charge = sum(leg['charge'] for leg in legs)
    return {'legs': legs, 'duration': duration, 'charge': charge,
            'mean_current': charge / duration}


def endurance_hours(params: ModelParams | None = None, draw: dict | None = None) -> float:
    """Hours a full battery lasts at the typical mission's mean draw."""
    params = default_params() if params is None else params
    draw = mission_draw(params) if draw is None else draw
    return params.battery_capacity / draw['mean_current']


def main(argv=None) -> int:
    """Command line: print the typical mission's measured draw and what it implies."""
    parser = argparse.ArgumentParser(prog='python -m ampsphere_sim.endurance',
                                     description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    params = default_params()
    draw = mission_draw(params)
    for leg in draw['legs']:
        print('%-5s %5.0f s  %6.1f m  mean draw %.3f A' % (
            leg['medium'], leg['duration'], leg['distance'], leg['mean_current']))
    print('typical mission: mean draw %.3f A (base %.3f A); 1 h needs %.3f A h; the %.3f A h '
          'pack lasts %.2f h' % (draw['mean_current'], params.base_current,
                                 draw['mean_current'], params.battery_capacity,
                                 endurance_hours(params, draw)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
