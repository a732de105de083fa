"""The setup tools: the wheel CMake fix and the incremental workspace build."""

import importlib.util
import os
from pathlib import Path
import subprocess
import sys

import numpy
import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location('fix_wheel_cmake',
                                               ROOT / 'tools' / 'fix_wheel_cmake.py')
fix_wheel_cmake = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fix_wheel_cmake)

EXPORT_TEMPLATE = (
    'set_target_properties(pkg__rosidl_generator_py PROPERTIES\n'
    '  INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp{v}-cp{v}/include/python3.{m};'
    '/opt/python/cp{v}-cp{v}/lib/python3.{m}/site-packages/numpy/_core/include"\n)\n')


@pytest.mark.parametrize('minor', [10, 11, 12, 13])
def test_fix_repoints_build_image_paths_for_any_python(tmp_path, minor):
    """If an export file names the wheel image's Python 3.X paths, then both are repointed."""
    cmake = tmp_path / 'share' / 'some_msgs' / 'cmake'
    cmake.mkdir(parents=True)
    target = cmake / 'export_some_msgs__rosidl_generator_pyExport.cmake'
    target.write_text(EXPORT_TEMPLATE.format(v=f'3{minor}', m=minor))
    assert fix_wheel_cmake.main(['--prefix', str(tmp_path), '--check']) == 1
    assert fix_wheel_cmake.main(['--prefix', str(tmp_path)]) == 0
    text = target.read_text()
    assert '/opt/python' not in text
    py_inc, np_inc = fix_wheel_cmake.target_dirs()
    assert f'"{py_inc};{np_inc}"' in text
    assert np_inc == numpy.get_include()
    assert os.path.isfile(os.path.join(py_inc, 'Python.h'))
    # Idempotent: a second run changes nothing and the check passes.
    before = target.stat().st_mtime_ns
    assert fix_wheel_cmake.main(['--prefix', str(tmp_path)]) == 0
    assert target.stat().st_mtime_ns == before
    assert fix_wheel_cmake.main(['--prefix', str(tmp_path), '--check']) == 0


def test_the_venv_has_no_unfixed_export_files():
    """If setup ran, then no exported CMake target of the venv points into /opt/python."""
    assert fix_wheel_cmake.main(['--prefix', sys.prefix, '--check']) == 0


@pytest.mark.timeout(900)  # a build after a change (600 s bound)
def test_second_build_is_a_no_op():
    """If nothing changed since the last build, then the workspace build does nothing."""
    proc = subprocess.run([str(ROOT / 'tools' / 'build_ws.sh')], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    assert 'workspace up to date' in proc.stderr
