"""Helpers shared by the compiled kernel's modules.

numba's ``njit`` (or a stand-in; :mod:`ampsphere_sim.jit`), the scalar cross product, the
addition of a force at a point to a wrench, and the flush of stale numba caches.
"""

import hashlib
import os

from ampsphere_sim.jit import HAVE_NUMBA, njit

__all__ = ['add_wrench', 'cross', 'flush_stale_caches', 'HAVE_NUMBA', 'njit']


def flush_stale_caches(sources, functions, anchor, stamp_name: str) -> None:
    """Flush the numba caches of ``functions`` when any module of ``sources`` changed.

    numba keys a cached function on its own file only: a caller would keep a stale copy of
    a callee edited in another file. One SHA-256 digest of all the ``sources`` modules'
    files, stored as ``stamp_name`` in ``anchor``'s cache directory, detects that; when it
    differs every function's cache is flushed and the new digest written. Without numba,
    or without a cache directory, nothing happens.
    """
    if not HAVE_NUMBA:
        return
    digest = hashlib.sha256()
    for mod in sources:
        with open(mod.__file__, 'rb') as f:
            digest.update(f.read())
    value = digest.hexdigest()
    try:
        stamp = os.path.join(anchor._cache._cache_path, stamp_name)
    except AttributeError:
        return
    try:
        with open(stamp, encoding='ascii') as f:
            if f.read().strip() == value:
                return
    except OSError:
        pass
    for obj in functions:
        cache = getattr(obj, '_cache', None)
        if cache is not None and hasattr(cache, 'flush'):
            cache.flush()
    try:
        with open(stamp, 'w', encoding='ascii') as f:
            f.write(value + '\n')
    except OSError:
        pass


@njit(cache=True)
def cross(a0, a1, a2, b0, b1, b2):
    """Cross product a x b of two 3-vectors given by their components."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def add_wrench(ft, rx, ry, rz, fx, fy, fz):
    """Add the force f [N] applied at r [m] (from the centre) to the wrench ``ft``; return r x f.

    ``ft[0:3]`` is the force and ``ft[3:6]`` the moment about the centre [N m].
    """
    ft[0] += fx
    ft[1] += fy
    ft[2] += fz
    t0, t1, t2 = cross(rx, ry, rz, fx, fy, fz)
    ft[3] += t0
    ft[4] += t1
    ft[5] += t2
    return t0, t1, t2
