"""Helpers shared by the compiled kernel's modules.

numba's ``njit`` (or a stand-in) and the scalar cross product.
"""

try:  # pragma: no cover - exercised implicitly when numba is installed
    from numba import njit
    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        """Return the function unchanged (numba unavailable)."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


@njit(cache=True)
def cross(a0, a1, a2, b0, b1, b2):
    """Cross product a x b of two 3-vectors given by their components."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
