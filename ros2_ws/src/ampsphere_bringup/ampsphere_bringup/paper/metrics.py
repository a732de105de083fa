"""Numbers read off a run's bags that several experiments share.

Stick times, settling times, peak-to-peak spans and the fin-contact curvature.
"""

import math
from typing import Optional

from ampsphere_bag.errors import BagError
from ampsphere_sim.model.fins import touch_lean_angle
from ampsphere_sim.model.params import default_params
import numpy as np

from .series import first_time, Run

# ---- helpers ----------------------------------------------------------------------------------


def stick_on(run: Run, above: float = 1550.0) -> float:
    """Graph time [s] at which the roll ESC first received a pulse above ``above`` us.

    The ESC's input is the pilot's CH1 as the receiver passes it on (in MANUAL), published
    every tick; it marks the stick change without depending on the radio frames' topic.
    """
    esc = run.esc('roll')
    t = first_time(esc['t'], esc['input_us'] > above)
    if t is None:
        raise BagError(f'{run.path}: the roll ESC never saw a pulse above {above:g} us')
    return t


def since(t0: Optional[float], t: Optional[float]) -> float:
    return t - t0 if t is not None and t0 is not None else math.nan


def peak_to_peak(t, y, t0, t1) -> float:
    sel = (t >= t0) & (t <= t1)
    return float(np.ptp(y[sel])) if sel.any() else math.nan


def curvature_threshold(params=None) -> float:
    """[1/m] path curvature at which a fin first reaches flat ground: sin(lean) / R."""
    params = params or default_params()
    return math.sin(touch_lean_angle(params)) / params.radius


def settle_time(t, y, target, band, t0) -> float:
    """Time after ``t0`` from which ``|y - target| <= band`` holds to the end (nan: never)."""
    sel = t >= t0
    t, y = t[sel], y[sel]
    outside = np.flatnonzero(np.abs(y - target) > band)
    if not outside.size:
        return 0.0
    last = outside[-1]
    if last + 1 >= t.size:
        return math.nan
    return float(t[last + 1] - t0)
