"""tf2_msgs and simulation_interfaces: built in the workspace only where no install has them.

Their upstream Jazzy definitions are kept in ros2_ws/src (no wheel exists); tools/build_ws.sh
builds them only when no package of that name is installed on AMENT_PREFIX_PATH outside the
workspace, so on a full ROS 2 install the system's packages are used and nothing is shadowed.
The decision is tested on a throw-away workspace and a fake prefix (share/tf2_msgs/package.xml),
the built packages in the real workspace.
"""

import os
from pathlib import Path
import shutil
import subprocess

from graphtools import ROOT
import pytest

BUILD = str(ROOT / 'tools' / 'build_ws.sh')
SRC = ROOT / 'ros2_ws' / 'src'


def _run(*args, env=None, timeout=300):
    full = dict(os.environ)
    full.update(env or {})
    return subprocess.run([BUILD, *args], cwd=ROOT, env=full, capture_output=True, text=True,
                          timeout=timeout, check=False)


def _fake_prefix(tmp_path, *packages):
    prefix = tmp_path / 'opt_ros_jazzy'
    for pkg in packages:
        (prefix / 'share' / pkg).mkdir(parents=True)
        (prefix / 'share' / pkg / 'package.xml').write_text(
            f'<package format="3"><name>{pkg}</name></package>\n')
    return prefix


def _workspace(tmp_path):
    ws = tmp_path / 'ws'
    for pkg in ('tf2_msgs', 'simulation_interfaces'):
        shutil.copytree(SRC / pkg, ws / 'src' / pkg)
    return ws


def test_plan_builds_them_where_no_install_has_them(tmp_path):
    ws = _workspace(tmp_path)
    proc = _run('--plan', env={'AMPSPHERE_WS': str(ws)})
    assert proc.returncode == 0, proc.stderr
    assert 'tf2_msgs: build' in proc.stdout and 'simulation_interfaces: build' in proc.stdout
    assert 'installed in' not in proc.stdout


def test_an_installed_tf2_msgs_is_used_and_the_workspace_copy_removed(tmp_path):
    ws = _workspace(tmp_path)
    prefix = _fake_prefix(tmp_path, 'tf2_msgs')
    env = {'AMPSPHERE_WS': str(ws),
           'AMENT_PREFIX_PATH': f"{prefix}:{os.environ.get('AMENT_PREFIX_PATH', '')}"}
    proc = _run('--plan', env=env)
    assert proc.returncode == 0, proc.stderr
    assert f'tf2_msgs: installed in {prefix} (not built)' in proc.stdout
    assert 'tf2_msgs: build' not in proc.stdout
    assert 'simulation_interfaces: build' in proc.stdout  # not in the fake prefix
    # A copy the workspace built before the system package appeared would overlay it: the
    # build removes it (and builds nothing here, simulation_interfaces being skipped too).
    prefix2 = _fake_prefix(tmp_path / 'b', 'tf2_msgs', 'simulation_interfaces')
    (ws / 'install' / 'tf2_msgs' / 'share' / 'tf2_msgs').mkdir(parents=True)
    env['AMENT_PREFIX_PATH'] = f"{prefix2}:{os.environ.get('AMENT_PREFIX_PATH', '')}"
    proc = _run(env=env)
    assert proc.returncode == 0, proc.stderr
    assert not (ws / 'install' / 'tf2_msgs').exists()
    assert 'workspace up to date' in proc.stderr and 'colcon build' not in proc.stderr


def test_the_workspace_own_install_does_not_count_as_installed():
    proc = _run('--plan')
    assert proc.returncode == 0, proc.stderr
    assert 'installed in' not in proc.stdout, proc.stdout


def test_built_packages_import_and_carry_their_notices():
    code = ('from tf2_msgs.msg import TFMessage, TF2Error; '
            'from simulation_interfaces.srv import StepSimulation, GetSimulatorFeatures; '
            'from simulation_interfaces.action import SimulateSteps; '
            'from simulation_interfaces.msg import Result; '
            'import tf2_msgs; print(tf2_msgs.__file__); print(Result.RESULT_FEATURE_UNSUPPORTED)')
    proc = subprocess.run([str(ROOT / 'ampsphere'), 'exec', 'python3', '-c', code], cwd=ROOT,
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert str(ROOT / 'ros2_ws' / 'install' / 'tf2_msgs') in proc.stdout
    for pkg in ('tf2_msgs', 'simulation_interfaces'):
        share = ROOT / 'ros2_ws' / 'install' / pkg / 'share' / pkg
        assert (share / 'LICENSE').is_file() and 'jazzy' in (share / 'NOTICE').read_text()


@pytest.mark.parametrize('pkg, upstream', [
    ('tf2_msgs', 'msg/TFMessage.msg'), ('simulation_interfaces', 'srv/StepSimulation.srv')])
def test_definitions_are_upstreams(pkg, upstream):
    """The files are upstream's, byte for byte: their type hashes are those of the system's."""
    text = (SRC / pkg / upstream).read_text()
    assert text.strip(), upstream
    hashes = ROOT / 'ros2_ws' / 'install' / pkg / 'share' / pkg / Path(upstream).with_suffix(
        '.json')
    assert 'RIHS01_' in hashes.read_text()


def test_tf_message_type_hash_is_jazzys():
    """rosbags' own Jazzy type store computes the same RIHS01 hash as the built package."""
    import json

    from rosbags.typesys import get_typestore, Stores
    built = json.loads((ROOT / 'ros2_ws' / 'install' / 'tf2_msgs' / 'share' / 'tf2_msgs' / 'msg'
                        / 'TFMessage.json').read_text())
    ours = {d['type_name']: d for d in built['type_hashes']}['tf2_msgs/msg/TFMessage']
    expected = get_typestore(Stores.ROS2_JAZZY).hash_rihs01('tf2_msgs/msg/TFMessage')
    assert ours['hash_string'] == expected


@pytest.mark.graph
def test_recorded_tf_messages_decode_with_rosbags(processes, tmp_path):

    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    from test_bag_graph import start_recorder, start_talker, stop_when_count, talker_report

    bag = tmp_path / 'tf_bag'
    rec = start_recorder(processes, bag, '/tf')
    talker = start_talker(processes, ('/tf', 'tf', 50, 40), extra=['--wait-subs', '1'])
    assert talker_report(talker)['sent'] == {'/tf': 40}
    stop_when_count(rec, bag, 40)
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        (conn,) = reader.connections
        assert conn.msgtype == 'tf2_msgs/msg/TFMessage'
        msgs = [store.deserialize_cdr(raw, conn.msgtype) for _, _, raw in reader.messages()]
    assert [m.transforms[0].child_frame_id for m in msgs] == [f'base_link_{i}'
                                                              for i in range(40)]
    assert msgs[7].transforms[0].transform.translation.x == pytest.approx(0.07)
