"""Pure core, thin node: only node modules import rclpy in the product packages.

In ampsphere_sim, ampsphere_control and ampsphere_bag, a module that imports rclpy must be a
node module (``*_node.py``), a command line (``cli.py``) or live in the package's ``ros/``
glue subpackage; everything else is a core that tests exercise without a graph.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / 'ros2_ws' / 'src'
PRODUCT_PACKAGES = ('ampsphere_sim', 'ampsphere_control', 'ampsphere_bag', 'ampsphere_view')


def _imports_rclpy(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module or '']
        else:
            continue
        if any(name.split('.')[0] == 'rclpy' for name in names):
            return True
    return False


@pytest.mark.parametrize('pkg', PRODUCT_PACKAGES)
def test_only_node_modules_import_rclpy(pkg):
    """If a core module imported rclpy, then this lists it."""
    root = SRC / pkg / pkg
    offenders = [str(path.relative_to(root)) for path in sorted(root.rglob('*.py'))
                 if _imports_rclpy(path) and not path.name.endswith('_node.py')
                 and path.name != 'cli.py' and 'ros' not in path.relative_to(root).parts[:-1]]
    assert not offenders, f'{pkg}: core modules importing rclpy: {offenders}'


def test_the_cores_exist():
    for pkg in PRODUCT_PACKAGES:
        cores = [p for p in (SRC / pkg / pkg).rglob('*.py') if not _imports_rclpy(p)]
        assert len(cores) >= 3, pkg


def test_shared_param_specs_are_pure():
    """If ampsphere_ros.paramspec (imported by every core) imported rclpy, then this fails.

    The rest of ampsphere_ros is ROS glue by definition (clock, executors, QoS, readers).
    """
    assert not _imports_rclpy(SRC / 'ampsphere_ros' / 'ampsphere_ros' / 'paramspec.py')
