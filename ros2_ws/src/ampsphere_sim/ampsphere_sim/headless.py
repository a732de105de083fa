"""Headless simulation without ROS (``ampsphere simulate``): constant inputs to CSV.

Writes a header line and one row per output sample (SI units, angles in radians) to
``--out`` or to stdout; diagnostics go to stderr. Bad arguments exit with status 2 and a
one-line message naming the argument; a bad ``--world`` file likewise, naming the file and
the key (``PATH: KEY: reason``, see docs/world.md).
"""

import argparse
import logging
import math
import sys

from ampsphere_sim.model.params import (
    default_params,
    load_params,
    parameter_doc,
    parameter_names,
    ParameterError,
    parse_assignment,
)
from ampsphere_sim.model.simulator import OUTPUT_COLUMNS, Simulator
from ampsphere_sim.world import load_world, MEDIUM_WORLDS, world_names, WorldError

LOG = logging.getLogger(__name__)


class UsageError(Exception):
    """A bad command-line argument (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def _float(name):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError('%s: expected a number, got %r'
                                             % (name, text)) from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError('%s: must be finite, got %r' % (name, text))
        return value
    return parse


def build_parser(prog: str) -> argparse.ArgumentParser:
    """Return the argument parser of the headless command."""
    p = _Parser(prog=prog, description='Run the robot model without ROS and write a CSV.',
                epilog='Parameter names for --set: see --list-params.')
    add_input_arguments(p)
    p.add_argument('--out', metavar='FILE', help='CSV output file (default: stdout)')
    p.add_argument('--list-params', action='store_true',
                   help='print the parameter names, units and values, then exit')
    return p


def add_input_arguments(p: argparse.ArgumentParser) -> None:
    """Add the run's inputs (world, fins, motor inputs, timing, parameters) to ``p``.

    ``ampsphere sweep`` takes the same inputs (docs/sweeps.md).
    """
    where = p.add_mutually_exclusive_group()
    where.add_argument('--medium', choices=('water', 'land'), default=None,
                       help='short for --world calm_water (water) or flat_land (land); '
                            'default: water')
    where.add_argument('--world', metavar='NAME|PATH', default=None,
                       help='a shipped world (%s) or a world YAML file (docs/world.md)'
                            % ', '.join(world_names()))
    p.add_argument('--fins', type=int, metavar='N', default=None,
                   help='total fin count, even, split between hemispheres (0 allowed; '
                        'default: from the parameters, 16)')
    roll = p.add_mutually_exclusive_group()
    roll.add_argument('--roll-torque', type=_float('--roll-torque'), metavar='NM',
                      help='constant rolling-motor torque tau_l on the shell [N m]')
    roll.add_argument('--roll-voltage', type=_float('--roll-voltage'), metavar='V',
                      help='constant rolling-motor terminal voltage [V] (motor model)')
    spin = p.add_mutually_exclusive_group()
    spin.add_argument('--spin-torque', type=_float('--spin-torque'), metavar='NM',
                      help='constant spinning-motor torque tau_r on the rotator [N m]')
    spin.add_argument('--spin-voltage', type=_float('--spin-voltage'), metavar='V',
                      help='constant spinning-motor terminal voltage [V] (motor model)')
    p.add_argument('--duration', type=_float('--duration'), metavar='S', default=10.0,
                   help='simulated time [s] (default 10)')
    p.add_argument('--rate', type=_float('--rate'), metavar='HZ', default=100.0,
                   help='output sample rate [Hz] (default 100)')
    p.add_argument('--max-step', type=_float('--max-step'), metavar='S', default=1e-3,
                   help='largest RK4 integration step [s] (default 0.001)')
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a parameter by name (repeatable), e.g. m_r=1.76, '
                        'r_f_scale=0.5, c_lmax=0.9; see --list-params')
    p.add_argument('--params', metavar='FILE.yaml',
                   help='parameter file (name: value, optionally under model:) applied on '
                        'top of the shipped defaults')
    p.add_argument('--paper-friction', action='store_true',
                   help="use the paper's constant frictional resistance R_f = 0.04 N")


def _params(args):
    params = load_params(args.params, default_params()) if args.params else default_params()
    extra = {}
    if args.fins is not None:
        if args.fins < 0 or args.fins % 2:
            raise UsageError('--fins: must be an even count >= 0, got %d' % args.fins)
        extra['n_fins'] = args.fins
    if args.paper_friction:
        extra['friction_model'] = 'paper'
    for text in args.set:
        name, value = parse_assignment(text)
        extra[name] = value
    return params.with_overrides(extra)


def _fmt(value):
    if isinstance(value, bool):
        return '1' if value else '0'
    if isinstance(value, str):
        return value
    return '%.10g' % value


def check_timing(args) -> None:
    """Raise UsageError for a negative duration or a non-positive rate or step."""
    if args.duration < 0.0:
        raise UsageError('--duration: must be >= 0 s, got %g' % args.duration)
    if args.rate <= 0.0:
        raise UsageError('--rate: must be > 0 Hz, got %g' % args.rate)
    if args.max_step <= 0.0:
        raise UsageError('--max-step: must be > 0 s, got %g' % args.max_step)


def params_from_args(args, overrides=None):
    """Return the model parameters the arguments give, then ``overrides`` on top."""
    params = _params(args)
    return params.with_overrides(overrides) if overrides else params


def build_simulator(args, params, world=None):
    """Return ``(simulator, where)`` of the arguments' world and constant inputs."""
    if world is not None:
        sim = Simulator(params, world=world, max_step=args.max_step)
        where = f'world {world.name}'
    else:
        medium = args.medium or 'water'
        sim = Simulator(params, medium=medium, max_step=args.max_step)
        where = f'world {MEDIUM_WORLDS[medium]}'
    if args.roll_voltage is not None:
        sim.set_roll_voltage(args.roll_voltage)
    else:
        sim.set_roll_torque(args.roll_torque or 0.0)
    if args.spin_voltage is not None:
        sim.set_spin_voltage(args.spin_voltage)
    else:
        sim.set_spin_torque(args.spin_torque or 0.0)
    return sim, where


def samples(sim, duration: float, rate: float):
    """Yield the output rows (dicts keyed by OUTPUT_COLUMNS) at t = k / rate up to duration."""
    n = int(math.floor(duration * rate + 1e-9))
    out = sim.output()
    for k in range(n + 1):
        if k:
            out = sim.step(k / rate - sim.t)
        yield out.values


def run(args, stream, world=None) -> None:
    """Simulate the parsed arguments and write CSV rows to ``stream``.

    ``world``: the loaded ``--world`` (loaded here from ``args.world`` when not given).
    """
    check_timing(args)
    params = _params(args)
    if world is None and args.world is not None:
        world = load_world(args.world)
    sim, where = build_simulator(args, params, world)
    LOG.info('simulating %.3g s in %s with %d fins', args.duration, where, params.n_fins)
    stream.write(','.join(OUTPUT_COLUMNS) + '\n')
    for v in samples(sim, args.duration, args.rate):
        stream.write(','.join(_fmt(v[c]) for c in OUTPUT_COLUMNS) + '\n')
    out = sim.output()
    bal = sim.energy_balance()
    LOG.info('done: x = %.4f m, speed = %.4f m/s, energy residual %.3g J',
             out['x'], out['speed'], bal['residual'])


def exit_status(prog: str, body, user_errors=()) -> int:
    """Run ``body()`` and return the command's exit status.

    0 when it returns; 2 with one line ``PROG: error: ...`` for a user's mistake (a bad
    argument, parameter or world file, and the caller's own ``user_errors``); 1 with
    ``PROG: simulation failed: ...`` when the integration itself fails (FloatingPointError).
    """
    try:
        body()
    except (UsageError, ParameterError, WorldError) + tuple(user_errors) as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    except FloatingPointError as exc:
        sys.stderr.write('%s: simulation failed: %s\n' % (prog, exc))
        return 1
    return 0


def _list_params(args) -> None:
    params = _params(args)
    for name in parameter_names():
        sys.stdout.write('%-20s %-12s %s\n' % (name, getattr(params, name),
                                               parameter_doc(name)))


def _simulate(args) -> None:
    # Load the world before --out is opened: a bad world file leaves the old CSV intact.
    world = load_world(args.world) if args.world is not None else None
    if not args.out:
        run(args, sys.stdout, world)
        return
    try:
        with open(args.out, 'w', encoding='utf-8') as stream:
            run(args, stream, world)
    except OSError as exc:
        raise UsageError('--out: cannot write %s (%s)' % (args.out, exc.strerror)) from None


def main(argv=None, prog: str = 'ampsphere simulate') -> int:
    """Entry point; return the exit status (0 ok, 1 simulation failure, 2 bad argument)."""
    logging.basicConfig(level=logging.WARNING, format='%(name)s: %(message)s',
                        stream=sys.stderr)
    parser = build_parser(prog)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except UsageError as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    return exit_status(prog, lambda: (_list_params if args.list_params else _simulate)(args))

if __name__ == '__main__':
    sys.exit(main())
