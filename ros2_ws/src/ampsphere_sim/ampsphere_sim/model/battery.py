"""The 24 V lithium pack: open-circuit voltage against state of charge (one place).

The robot's battery is a 6S lithium pack (LiCoO2 / NMC cells, "LiPo" or "Li-ion": 4.20 V a
cell full). Its open-circuit voltage (OCV) does not fall linearly with the charge drawn: it
drops quickly from 4.20 V over the first 10-20 % of the charge, runs along a sloped plateau
(3.95 V at 70 %, 3.84 V at 50 %, 3.73 V at 20 %) and falls off a knee below about 10 %. The
table below is that resting curve per cell, the shape published for this chemistry's RC and
consumer cells, with 0 % placed at the knee's 3.50 V a cell (21.0 V for 6S): the usable
capacity ends there, before the ESC's undervoltage cut-off (19.2 V, 3.2 V a cell) under load.
See docs/model.md, Section 5.

The pack's OCV is the table scaled to the pack's full and empty voltages
(``battery_v_full``, ``battery_v_empty``): for 6S the table times 6. :func:`ocv` (NumPy,
vectorised) is the reference; :func:`ocv_compiled` is its numba twin, which the compiled
kernel calls (equal to it, tested); both interpolate linearly between the table's points and
clip the state of charge to [0, 1].
"""

from ampsphere_sim.jit import njit
import numpy as np

CELLS_6S = 6
# [-] state of charge (usable charge left / usable capacity), increasing.
SOC_TABLE = np.array([0.00, 0.05, 0.10, 0.15, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80,
                      0.90, 1.00])
# [V] resting open-circuit voltage of one LiCoO2 / NMC cell at SOC_TABLE.
CELL_OCV_TABLE = np.array([3.50, 3.62, 3.68, 3.71, 3.73, 3.77, 3.80, 3.84, 3.87, 3.95, 4.02,
                           4.11, 4.20])
# [-] the curve's shape: 0 at empty, 1 at full (what the pack's two voltages scale).
SHAPE_TABLE = (CELL_OCV_TABLE - CELL_OCV_TABLE[0]) / (CELL_OCV_TABLE[-1] - CELL_OCV_TABLE[0])


def ocv(soc, v_full: float, v_empty: float):
    """Open-circuit voltage [V] of the pack at state of charge ``soc`` (scalar or array).

    ``soc`` is clipped to [0, 1]; ``v_full`` and ``v_empty`` [V] are the pack's OCV at 1 and 0.
    """
    shape = np.interp(np.clip(soc, 0.0, 1.0), SOC_TABLE, SHAPE_TABLE)
    value = v_empty + (v_full - v_empty) * shape
    return float(value) if np.ndim(value) == 0 else value


def soc_at(voltage, v_full: float, v_empty: float):
    """State of charge [-] at which the pack's OCV is ``voltage`` [V] (inverse of :func:`ocv`)."""
    shape = (np.asarray(voltage, dtype=float) - v_empty) / (v_full - v_empty)
    value = np.interp(np.clip(shape, 0.0, 1.0), SHAPE_TABLE, SOC_TABLE)
    return float(value) if np.ndim(value) == 0 else value


@njit(cache=True)
def ocv_compiled(soc, v_full, v_empty):
    """Numba twin of :func:`ocv` for one scalar state of charge."""
    if soc <= 0.0:
        return v_empty
    if soc >= 1.0:
        return v_full
    n = SOC_TABLE.shape[0]
    k = 1
    while k < n - 1 and SOC_TABLE[k] < soc:
        k += 1
    s0 = SOC_TABLE[k - 1]
    f = (soc - s0) / (SOC_TABLE[k] - s0)
    shape = SHAPE_TABLE[k - 1] + f * (SHAPE_TABLE[k] - SHAPE_TABLE[k - 1])
    return v_empty + (v_full - v_empty) * shape


def energy_wh(capacity_ah: float, v_full: float, v_empty: float) -> float:
    """Energy [W h] the pack stores between full and empty: capacity x the curve's mean OCV."""
    soc = np.linspace(0.0, 1.0, 2001)
    return float(capacity_ah * np.trapezoid(ocv(soc, v_full, v_empty), soc))
