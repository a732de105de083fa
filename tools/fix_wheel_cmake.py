"""Repoint the ROS wheels' exported CMake targets at this venv's Python and numpy headers.

The ros-jazzy-* wheels are built in a manylinux image, and the exported CMake targets of every
installed message package (``<prefix>/share/<pkg>/cmake/*Export*.cmake``) hard-code that
image's include directories::

    /opt/python/cp3XX-cp3XX/include/python3.X
    /opt/python/cp3XX-cp3XX/lib/python3.X/site-packages/numpy/_core/include

CMake refuses a target whose INTERFACE_INCLUDE_DIRECTORIES do not exist, so ``colcon build`` of
any interface package (ours: ampsphere_msgs) fails until these paths name the include
directories of the Python and numpy that the venv actually uses. This script rewrites them in
place, inside the venv only. It is idempotent: a second run finds nothing to change. It works
for whatever Python 3.10-3.13 the venv runs, since it asks the running interpreter.

Run it with the venv's interpreter: ``.venv/bin/python tools/fix_wheel_cmake.py``.
"""

import argparse
import os
from pathlib import Path
import re
import sys
import sysconfig

# The wheel build image's paths; the numpy one must be matched before the bare Python one.
NUMPY_INCLUDE_RE = re.compile(
    r'/opt/python/cp3\d+-cp3\d+t?/lib/python3\.\d+t?/site-packages/numpy/(?:_core|core)/include')
PYTHON_INCLUDE_RE = re.compile(r'/opt/python/cp3\d+-cp3\d+t?/include/python3\.\d+t?')


def target_dirs():
    """Return (python_include, numpy_include) of the running interpreter."""
    import numpy
    py_inc = sysconfig.get_paths()['include']
    np_inc = numpy.get_include()
    for label, path in (('Python', py_inc), ('numpy', np_inc)):
        if not os.path.isdir(path):
            raise SystemExit(f'fix_wheel_cmake: {label} include directory {path} does not exist')
    return py_inc, np_inc


def fix_file(path, py_inc, np_inc):
    """Rewrite one CMake file; return True when it changed."""
    text = path.read_text()
    new = NUMPY_INCLUDE_RE.sub(np_inc, text)
    new = PYTHON_INCLUDE_RE.sub(py_inc, new)
    if new == text:
        return False
    tmp = path.with_suffix(path.suffix + '.tmp')
    tmp.write_text(new)
    os.replace(tmp, path)
    return True


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--prefix', default=sys.prefix,
                        help='install prefix holding share/*/cmake (default: this venv)')
    parser.add_argument('--check', action='store_true',
                        help='only report files that still need fixing; exit 1 if any')
    args = parser.parse_args(argv)
    py_inc, np_inc = target_dirs()
    files = sorted(Path(args.prefix, 'share').glob('*/cmake/*Export*.cmake'))
    stale = [f for f in files
             if NUMPY_INCLUDE_RE.search(f.read_text()) or PYTHON_INCLUDE_RE.search(f.read_text())]
    if args.check:
        for f in stale:
            print(f'needs fixing: {f}')
        return 1 if stale else 0
    changed = sum(fix_file(f, py_inc, np_inc) for f in stale)
    print(f'fix_wheel_cmake: {changed} of {len(files)} exported CMake files repointed to '
          f'{py_inc} and {np_inc}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
