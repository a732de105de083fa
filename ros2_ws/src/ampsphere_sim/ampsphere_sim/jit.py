"""numba's ``njit``, or a stand-in that returns the function unchanged when numba is missing.

The one place of that fallback: the kernel (:mod:`ampsphere_sim.model.kernel_util` re-exports
it), the battery curve and the world's compiled fields all decorate with this ``njit``. It lives
at the package's top so that :mod:`ampsphere_sim.world.compiled` can import it without loading
:mod:`ampsphere_sim.model` (whose simulator imports the world's compiled fields: a cycle).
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

__all__ = ['HAVE_NUMBA', 'njit']
