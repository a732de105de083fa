"""Helpers shared by the compiled kernel's modules.

numba's ``njit`` (or a stand-in; :mod:`ampsphere_sim.jit`) and the scalar cross product.
"""

from ampsphere_sim.jit import HAVE_NUMBA, njit

__all__ = ['cross', 'HAVE_NUMBA', 'njit']


@njit(cache=True)
def cross(a0, a1, a2, b0, b1, b2):
    """Cross product a x b of two 3-vectors given by their components."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
