"""The workspace is a correct ament workspace: what `ros2 run` and colcon users rely on.

These checks read the installed tree (ros2_ws/install, an isolated colcon install) and each
package's own files, so they keep holding as later packages add nodes.
"""

import ast
import os
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / 'ros2_ws' / 'src'
INSTALL = ROOT / 'ros2_ws' / 'install'
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml'))
PYTHON_PACKAGES = [p for p in PACKAGES if (SRC / p / 'setup.py').exists()]
REQUIREMENTS = (ROOT / 'requirements.txt').read_text()

# Third-party Python imports and the rosdep key a package.xml must name for each.
ROSDEP_KEYS = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'setuptools': 'python3-setuptools',
    'zstandard': 'python3-zstandard', 'lz4': 'python3-lz4', 'PIL': 'python3-pil',
    'mpl_toolkits': 'python3-matplotlib',
}
# Libraries with no rosdep key: a package.xml cannot name them (rosdep would fail on an unknown
# key), so they must be pinned in requirements.txt, which the README tells apt users to install.
PIP_ONLY = {'fluids': 'fluids', 'numba': 'numba', 'mcap': 'mcap',
            'mcap_ros2': 'mcap-ros2-support', 'rosbags': 'rosbags', 'foxglove': 'foxglove-sdk',
            'gymnasium': 'gymnasium',
            'distributed': 'distributed', 'pyarrow': 'pyarrow'}


def _package_xml(pkg):
    root = ET.parse(SRC / pkg / 'package.xml').getroot()
    deps = {e.text.strip() for tag in ('depend', 'exec_depend', 'build_depend',
                                       'buildtool_depend', 'test_depend')
            for e in root.findall(tag)}
    build_type = root.find('export/build_type').text.strip()
    return root.find('name').text.strip(), deps, build_type


def _console_scripts(pkg):
    tree = ast.parse((SRC / pkg / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return [elt.value.split('=')[0].strip() for elt in value.elts]
    return []


def _imports(pkg):
    names = set()
    for path in (SRC / pkg / pkg).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names


def test_expected_packages_exist():
    """If the layout is right, then the three product packages and the interfaces exist."""
    for pkg in ('ampsphere_msgs', 'ampsphere_sim', 'ampsphere_control'):
        assert pkg in PACKAGES


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_xml_is_consistent(pkg):
    name, _, build_type = _package_xml(pkg)
    assert name == pkg
    expected = 'ament_python' if pkg in PYTHON_PACKAGES else 'ament_cmake'
    assert build_type == expected


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_installed_with_ament_markers(pkg):
    """If colcon built the workspace, each package has its ament index marker and package.xml."""
    prefix = INSTALL / pkg
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).is_file()
    assert (prefix / 'share' / pkg / 'package.xml').is_file()
    assert (INSTALL / 'setup.bash').is_file()


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_executables_are_where_ros2_run_looks(pkg):
    """If setup.py declares a console script, then it is at install/<pkg>/lib/<pkg>/<exe>."""
    assert (SRC / pkg / 'resource' / pkg).is_file()
    cfg = (SRC / pkg / 'setup.cfg').read_text()
    assert f'$base/lib/{pkg}' in cfg
    for exe in _console_scripts(pkg):
        path = INSTALL / pkg / 'lib' / pkg / exe
        assert path.is_file(), f'{path} missing'
        assert os.access(path, os.X_OK)


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_package_xml_declares_every_import(pkg):
    """If a package's code imports a ROS package or library, then package.xml declares it."""
    _, deps, _ = _package_xml(pkg)
    stdlib = set(sys.stdlib_module_names)
    missing = []
    for name in sorted(_imports(pkg)):
        if name in stdlib or name == pkg:
            continue
        if name in PIP_ONLY:
            if f'{PIP_ONLY[name]}==' not in REQUIREMENTS:
                missing.append(f'{name} (pinned in requirements.txt as {PIP_ONLY[name]})')
            continue
        key = ROSDEP_KEYS.get(name, name)
        if key not in deps:
            missing.append(f'{name} (as {key})')
    assert not missing, f'{pkg}/package.xml does not declare: {", ".join(missing)}'


def test_interfaces_are_installed():
    """If ampsphere_msgs built, then its interfaces are indexed and their .msg files installed."""
    share = INSTALL / 'ampsphere_msgs' / 'share'
    index = share / 'ament_index' / 'resource_index' / 'rosidl_interfaces' / 'ampsphere_msgs'
    listed = set(index.read_text().split())
    for name in ('RcFrame', 'RcOverride', 'ReceiverStatus', 'EscState', 'RobotState',
                 'PidState'):
        assert f'msg/{name}.msg' in listed
        assert (share / 'ampsphere_msgs' / 'msg' / f'{name}.msg').is_file()
    assert 'srv/StepSimulation.srv' in listed


def test_messages_carry_the_contract_fields():
    """If a tool depends on the documented field names, then they exist with the right types."""
    from ampsphere_msgs.msg import EscState, RcFrame, RcOverride, ReceiverStatus, RobotState
    frame = RcFrame()
    assert len(frame.channels_us) == 9 and frame.channels_us.dtype.name == 'uint16'
    assert {'header', 'transmitter_id', 'sequence'} <= set(RcFrame.get_fields_and_field_types())
    assert RcOverride.RELEASE == 0 and RcOverride.NO_CHANGE == 65535
    status = set(ReceiverStatus.get_fields_and_field_types())
    assert {'link_ok', 'failsafe', 'mode', 'bound_transmitter_id', 'frame_rate_hz',
            'frames_accepted', 'frames_rejected', 'outputs_us'} <= status
    assert ReceiverStatus.MODE_MANUAL != ReceiverStatus.MODE_AUTO
    assert {'duty', 'voltage', 'supply_voltage', 'armed', 'fault'} <= set(
        EscState.get_fields_and_field_types())
    state = RobotState.get_fields_and_field_types()
    for coord in ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r'):
        assert state[coord] == 'double' and state[coord + '_dot'] == 'double'
    for field in ('speed', 'medium', 'immersion_depth', 'battery_voltage', 'fins_touch_ground'):
        assert field in state
    assert len({RobotState.MEDIUM_LAND, RobotState.MEDIUM_WATER, RobotState.MEDIUM_SHORE}) == 3


def test_nothing_reads_outside_the_clone():
    """If the project is self-contained, then no file of the clone refers to a ../shared folder."""
    listed = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                            cwd=ROOT, capture_output=True, text=True, check=True).stdout
    offenders = []
    for rel in listed.splitlines():
        path = ROOT / rel
        if rel == 'tests/test_workspace_layout.py' or not path.is_file():
            continue
        for line in path.read_text(errors='ignore').splitlines():
            # A line that checks for the path ("... not in text") is a guard, not a use.
            if ('../shared' in line or '/work/shared' in line) and ' not in ' not in line:
                offenders.append(rel)
                break
    assert not offenders, offenders
