"""``ampsphere simulate``: the headless model, to CSV (ampsphere_sim.headless) or to a bag.

Adds to the headless command ``--bag DIR`` (write the run as the graph records it:
``state``, ``odom``, ``esc/roll``, ``esc/spin``; readable by ``ampsphere bag`` and rosbags)
and ``--inputs PROFILE.yaml`` (piecewise-linear voltages or sticks against time, the format
``ampsphere identify`` reads; sticks go through the ESC core). Without either it is exactly
``ampsphere_sim.headless``. The run is stepped as ``identify`` replays it (10 ms ticks).
"""

import logging
import sys

from ampsphere_bag.errors import BagError
from ampsphere_bringup.ident_io import stick_to_duty, write_run_bag
from ampsphere_sim import headless
from ampsphere_sim.identify.replay import Run, simulate_run, TICK
from ampsphere_sim.identify.signals import InputError, load_profile, Signal
from ampsphere_sim.model.simulator import OUTPUT_COLUMNS
from ampsphere_sim.world import load_world, MEDIUM_WORLDS
import numpy as np


def build_parser(prog: str):
    """Return the headless parser with the recording options."""
    p = headless.build_parser(prog)
    g = p.add_argument_group('recording (identification)')
    g.add_argument('--bag', metavar='DIR',
                   help='write the run as a bag directory (MCAP): state and odom at --rate, '
                        'esc/roll and esc/spin every 10 ms tick; replaces a bag there')
    g.add_argument('--inputs', metavar='PROFILE.yaml',
                   help='piecewise-linear inputs against time (roll_voltage, spin_voltage, '
                        'roll_stick, spin_stick; docs/identification.md)')
    g.add_argument('--noise', type=headless._float('--noise'), default=0.0, metavar='M',
                   help='with --bag: Gaussian noise [m] added to the recorded x, y (default 0)')
    g.add_argument('--seed', type=int, default=0, metavar='N', help='seed of --noise')
    g.add_argument('--namespace', default='ampsphere', metavar='NS',
                   help='robot namespace of the bag topics (default ampsphere)')
    return p


def _signals(args):
    if args.inputs:
        if any(v is not None for v in (args.roll_voltage, args.spin_voltage, args.roll_torque,
                                       args.spin_torque)):
            raise headless.UsageError('--inputs: give the inputs in the profile or as '
                                      '--roll-voltage/--spin-voltage, not both')
        profile = load_profile(args.inputs)
        out = {m: (stick_to_duty(s) if s is not None and s.kind == 'stick' else s)
               for m, s in (('roll', profile['roll']), ('spin', profile['spin']))}
        return out, profile['initial_yaw']
    if args.roll_torque is not None or args.spin_torque is not None:
        raise headless.UsageError('--bag: torque inputs have no ESC to record; give voltages '
                                  '(--roll-voltage, --spin-voltage or --inputs)')
    return {m: (None if v is None else Signal(np.array([0.0]), np.array([v])))
            for m, v in (('roll', args.roll_voltage), ('spin', args.spin_voltage))}, None


def _run(args):
    if args.duration <= 0.0:
        raise headless.UsageError('--duration: must be > 0 s, got %g' % args.duration)
    if args.rate <= 0.0 or args.max_step <= 0.0 or args.noise < 0.0:
        raise headless.UsageError('--rate and --max-step must be > 0, --noise >= 0')
    params = headless._params(args)
    world = load_world(args.world if args.world is not None
                       else MEDIUM_WORLDS[args.medium or 'water'])
    signals, yaw = _signals(args)
    initial = {'x': world.start.x, 'y': world.start.y}
    if yaw is not None:
        initial['psi'] = yaw
    run = Run('simulate', np.array([0.0, args.duration]), np.zeros(2), None, world,
              signals['roll'], signals['spin'], initial)
    if args.bag:
        summary = write_run_bag(args.bag, params, run, args.rate, args.namespace,
                                args.max_step, args.noise, args.seed)
        sys.stderr.write('wrote %s: %.3g s, x = %.4f m, speed = %.4f m/s\n'
                         % (args.bag, summary['t_end'], summary['x'], summary['speed']))
    if args.out or not args.bag:
        _csv(args, params, run)


def _csv(args, params, run):
    every = max(1, int(round(1.0 / (args.rate * TICK))))
    rows = []

    def sink(out, roll, spin):
        if len(rows) % every == 0 or roll is None:
            v = out.values
            rows.append(','.join(headless._fmt(v[c]) for c in OUTPUT_COLUMNS))
        else:
            rows.append(None)

    simulate_run(params, run, 0.0, TICK, args.max_step, sink=sink)
    text = ','.join(OUTPUT_COLUMNS) + '\n' + ''.join(r + '\n' for r in rows if r is not None)
    if args.out:
        try:
            with open(args.out, 'w', encoding='utf-8') as stream:
                stream.write(text)
        except OSError as exc:
            raise headless.UsageError('--out: cannot write %s (%s)'
                                      % (args.out, exc.strerror)) from None
    else:
        sys.stdout.write(text)


def main(argv=None, prog: str = 'ampsphere simulate') -> int:
    """Entry point; exit status 0 ok, 1 simulation failure, 2 bad argument or file."""
    argv = sys.argv[1:] if argv is None else list(argv)
    logging.basicConfig(level=logging.WARNING, format='%(name)s: %(message)s',
                        stream=sys.stderr)
    try:
        args = build_parser(prog).parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    except headless.UsageError as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    if not args.bag and (args.noise or args.seed or args.namespace != 'ampsphere'):
        sys.stderr.write('%s: error: --noise, --seed and --namespace need --bag\n' % prog)
        return 2
    if not (args.bag or args.inputs) or args.list_params:
        return headless.main(argv, prog)
    return headless.exit_status(prog, lambda: _run(args),
                                (InputError, BagError, ValueError))

if __name__ == '__main__':
    sys.exit(main())
