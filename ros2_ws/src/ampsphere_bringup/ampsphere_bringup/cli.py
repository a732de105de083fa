"""The ``ampsphere`` command line: one entry for every tool of the project.

Each subcommand lives in its own module and is imported only when it runs, so that
``ampsphere --help`` is fast and a subcommand's dependencies never slow another one down.
``exec`` is handled by the ``./ampsphere`` shell wrapper (it replaces itself with the command
inside the environment); it is listed here so that ``--help`` shows it.
"""

import argparse
import importlib
import importlib.util
import sys

# name -> (module, function taking (argv, prog) and returning an exit code, one-line help)
SUBCOMMANDS = {
    'exec': (None, None, 'run any command inside the environment: ampsphere exec CMD [ARGS...]'),
    'env': ('ampsphere_bringup.envinfo', 'main',
            'show the environment: ROS distro, RMW, domain id, discovery range, paths'),
    'demo': ('ampsphere_bringup.demo', 'main',
             "run the main job (what `make demo` runs): the paper's experiments, the report"),
    'report': ('ampsphere_bringup.demo', 'report_main',
               're-render out/report.html from the bags in out/bags and out/bench.json'),
    'simulate': ('ampsphere_bringup.simulate', 'main',
                 'run the physics model without ROS and write a CSV (or a bag: --bag)'),
    'sweep': ('ampsphere_bringup.sweep', 'main',
              'run the model over a grid or samples of its parameters (local cores or Dask)'),
    'calibrate': ('ampsphere_sim.calibrate', 'main',
                  'fit the empirical model coefficients to the paper (scipy.optimize)'),
    'identify': ('ampsphere_bringup.identify', 'main',
                 'fit model parameters to recorded runs (bags, tracked CSVs)'),
    'up': ('ampsphere_bringup.up', 'main', 'start the node graph (one process per node)'),
    'teleop': ('ampsphere_bringup.teleop', 'main',
               "fly the robot: the pilot's transmitter, by keyboard or a mission"),
    'echo': ('ampsphere_bringup.ros2cli.main', 'echo_main',
             'print the messages of a topic (alias of topic echo)'),
    'topic': ('ampsphere_bringup.ros2cli.main', 'topic_main',
              'ros2 topic: list, info, type, find, hz, bw, delay, echo, pub'),
    'node': ('ampsphere_bringup.ros2cli.main', 'node_main', 'ros2 node: list, info'),
    'param': ('ampsphere_bringup.ros2cli.main', 'param_main',
              'ros2 param: list, get, set, describe, dump, load'),
    'service': ('ampsphere_bringup.ros2cli.main', 'service_main',
                'ros2 service: list, type, find, call'),
    'interface': ('ampsphere_bringup.ros2cli.main', 'interface_main',
                  'ros2 interface: list, show, packages, package'),
    'daemon': ('ampsphere_bringup.ros2cli.daemon', 'daemon_main',
               "the verbs' graph daemon (ros2 daemon): start, stop, status"),
    'bag': ('ampsphere_bag.cli', 'main',
            'record, play, info, export, recover, analyze bags (ros2 bag)'),
    'view': ('ampsphere_view.cli', 'main',
             'serve the running graph to Foxglove (3D scene, every topic, teleop)'),
    'bench': ('ampsphere_bringup.bench', 'main', 'run the benchmarks, write out/bench.json'),
}


def available():
    """Return the subcommands whose module is installed, in declaration order."""
    names = []
    for name, (module, _, _) in SUBCOMMANDS.items():
        if module is None or importlib.util.find_spec(module) is not None:
            names.append(name)
    return names


def build_parser():
    parser = argparse.ArgumentParser(
        prog='ampsphere',
        description='Simulator of the amphibious spherical robot with assistant fins, as a '
                    'ROS 2 Jazzy graph. Every subcommand runs inside the project environment '
                    '(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless you set it).',
        epilog='Run `ampsphere SUBCOMMAND --help` for the options of one subcommand.')
    sub = parser.add_subparsers(dest='command', metavar='SUBCOMMAND')
    for name in available():
        sub.add_parser(name, help=SUBCOMMANDS[name][2], add_help=False)
    return parser


def _installed(name):
    """Return True if subcommand ``name``'s module is installed (only that one is looked up)."""
    module = SUBCOMMANDS.get(name, (None,))[0]
    return name in SUBCOMMANDS and (module is None
                                    or importlib.util.find_spec(module) is not None)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ('-h', '--help'):
        build_parser().print_help()
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    # Only the asked subcommand's module is looked up: finding them all imports every
    # package's __init__ (a verb answered by the daemon must start in well under 1 s).
    if not _installed(name):
        parser = build_parser()
        parser.print_usage(sys.stderr)
        sys.stderr.write(f"ampsphere: error: unknown subcommand '{name}' "
                         f"(choose from {', '.join(available())})\n")
        return 2
    module, func, _ = SUBCOMMANDS[name]
    if module is None:
        sys.stderr.write('ampsphere: exec is run by the ./ampsphere wrapper: '
                         './ampsphere exec CMD [ARGS...]\n')
        return 2
    entry = getattr(importlib.import_module(module), func)
    try:
        return int(entry(rest, prog=f'ampsphere {name}') or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
