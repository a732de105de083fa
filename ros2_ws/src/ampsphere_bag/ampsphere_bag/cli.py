"""``ampsphere bag``: record, play, info, export, recover, analyze, viz -- like ``ros2 bag``.

Bags are rosbag2 bag directories (``metadata.yaml`` version 9 + ``<name>_<i>.mcap``) that
``ros2 bag`` (Jazzy, mcap storage), Foxglove and the ``mcap`` / ``rosbags`` libraries read.
Errors are one line on stderr (``ampsphere bag CMD: error: ...``) with exit status 1; usage
errors exit 2; warnings about damaged input are ``ampsphere bag CMD: warning: ...`` lines and
the command goes on with what it can read.
"""

import argparse
import json
import logging
import os
import sys
import time

from .errors import BagError

COMPRESSIONS = ('zstd', 'lz4', 'none')
# rosbag2's mcap storage presets -> chunk compression of this writer
PRESETS = {'none': 'zstd', 'fastwrite': 'none', 'zstd_fast': 'zstd', 'zstd_small': 'zstd'}


class _LineHandler(logging.Handler):
    """Log records as ``PROG: warning: message`` lines on stderr."""

    def __init__(self, prog):
        super().__init__(logging.WARNING)
        self.prog = prog

    def emit(self, record):
        try:
            text = ' '.join(record.getMessage().split())
            level = 'error' if record.levelno >= logging.ERROR else 'warning'
            sys.stderr.write(f'{self.prog}: {level}: {text}\n')
        except Exception:  # noqa: BLE001 - never let logging break a command
            pass


def _setup_logging(prog):
    logger = logging.getLogger('ampsphere_bag')
    for handler in list(logger.handlers):
        if isinstance(handler, _LineHandler):
            logger.removeHandler(handler)
    logger.addHandler(_LineHandler(prog))
    logger.setLevel(logging.WARNING)
    logger.propagate = False


def _say(prog, text):
    sys.stderr.write(f'{prog}: {text}\n')
    sys.stderr.flush()


# -- argument types --------------------------------------------------------------------------

def _nonneg_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not value >= 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'{text!r} must be a finite number >= 0')
    return value


def _pos_float(text):
    value = _nonneg_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'{text!r} must be > 0')
    return value


def _nonneg_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < 0:
        raise argparse.ArgumentTypeError(f'{text!r} must be >= 0')
    return value


def _pos_int(text):
    value = _nonneg_int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'{text!r} must be > 0')
    return value


def _key_value(text):
    if '=' not in text:
        raise argparse.ArgumentTypeError(f'{text!r} is not KEY=VALUE')
    key, value = text.split('=', 1)
    return key, value


# -- parsers ---------------------------------------------------------------------------------

_RECORD_EPILOG = """\
compression: MCAP chunk compression, which Foxglove, the mcap tools and rosbag2's mcap plugin
read natively: --compression zstd (default), lz4 or none. ros2 bag's spellings are accepted:
--storage-preset-profile fastwrite (= none), zstd_fast / zstd_small (= zstd), and
--compression-format FMT (--compression-mode file|message is accepted but the compression is
always per chunk, inside the .mcap, never a .mcap.zstd file).

Differences from ros2 bag record: the subscriptions' keep-last depth is --subscription-depth
(default 1000, rosbag2 uses 10) so bursts are not dropped; log time is the middleware's
receive time of each message. Chunks are flushed at least every 0.5 s and metadata.yaml is
rewritten every second: after a crash, `ampsphere bag recover BAG` loses at most ~1 s.
Stop with Ctrl-C or SIGTERM; a one-line summary (messages per topic) is printed on stdout.
"""

_PLAY_EPILOG = """\
Control while playing (std_srvs/srv/Trigger services of the player node, default name
ampsphere_player; rosbag2 offers the same names with rosbag2_interfaces types):
  /ampsphere_player/pause  /resume  /toggle_paused  /play_next  /is_paused
e.g. `ampsphere exec python3 -c ...` or any ROS 2 client calling std_srvs/srv/Trigger.
Publishers offer the QoS recorded in the bag (reliable stays reliable, transient_local stays
latched). Exit status 0 at the end of the bag (and on Ctrl-C).
"""


def build_parser(prog='ampsphere bag'):
    parser = argparse.ArgumentParser(
        prog=prog, description='Record, play and inspect bags (rosbag2 layout, MCAP storage).',
        epilog='Run `%(prog)s COMMAND --help` for the options of one command.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')

    for add in (_add_record, _add_play, _add_file_commands, _add_analyze, _add_viz):
        add(sub)
    return parser


def _add_record(sub):
    """``record``: ros2 bag record's options."""
    rec = sub.add_parser('record', help='record topics into a bag (ros2 bag record)',
                         description='Record topics of the ROS graph into a bag directory.',
                         epilog=_RECORD_EPILOG,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    rec.add_argument('topics', nargs='*', metavar='TOPIC', help='topics to record')
    rec.add_argument('-a', '--all', '--all-topics', dest='all', action='store_true',
                     help='record every topic (hidden ones only with --include-hidden-topics)')
    rec.add_argument('-e', '--regex', default=None,
                     help='also record topics whose name matches this regular expression')
    rec.add_argument('-x', '--exclude-regex', '--exclude', dest='exclude_regex', default=None,
                     help='do not record topics matching this regular expression')
    rec.add_argument('--exclude-topics', nargs='+', default=[], metavar='TOPIC',
                     help='do not record these topics')
    rec.add_argument('--topic-types', nargs='+', default=[], metavar='TYPE',
                     help='also record topics of these types (pkg/msg/Type)')
    rec.add_argument('--exclude-topic-types', nargs='+', default=[], metavar='TYPE',
                     help='do not record topics of these types')
    rec.add_argument('--include-hidden-topics', action='store_true',
                     help='also record hidden topics (a name part starting with _)')
    rec.add_argument('--include-unpublished-topics', action='store_true',
                     help='also subscribe to selected topics that have no publisher yet')
    rec.add_argument('-o', '--output', default=None, metavar='DIR',
                     help='bag directory to create (default: rosbag2_YYYY_MM_DD-HH_MM_SS)')
    rec.add_argument('-s', '--storage', default='mcap', choices=('mcap',),
                     help='storage plugin (only mcap)')
    rec.add_argument('-b', '--max-bag-size', type=_nonneg_int, default=0, metavar='BYTES',
                     help='split the bag into a new file at this size (0: never)')
    rec.add_argument('-d', '--max-bag-duration', type=_nonneg_float, default=0.0, metavar='S',
                     help='split the bag into a new file after this many seconds (0: never)')
    rec.add_argument('--max-index-memory', type=_pos_int, default=None,
                     metavar='BYTES',
                     help='split the bag into a new file once the chunk indexes kept in memory '
                     "for the file's summary reach this (default 4 MiB, some 7 hours of a "
                     "recording of 20 topics): bounds the recorder's memory")
    rec.add_argument('--compression', choices=COMPRESSIONS, default=None,
                     help='MCAP chunk compression (default zstd)')
    rec.add_argument('--compression-format', choices=COMPRESSIONS + ('',), default=None,
                     help='ros2 bag spelling of --compression')
    rec.add_argument('--compression-mode', choices=('none', 'file', 'message'), default=None,
                     help='accepted for ros2 bag compatibility; compression is per chunk')
    rec.add_argument('--storage-preset-profile', choices=sorted(PRESETS), default=None,
                     help='ros2 bag mcap presets: fastwrite = no compression, else zstd')
    rec.add_argument('-p', '--polling-interval', type=_pos_float, default=100.0, metavar='MS',
                     help='how often the graph is searched for new topics (default 100 ms)')
    rec.add_argument('--no-discovery', action='store_true',
                     help='only record topics present at start')
    rec.add_argument('--use-sim-time', action='store_true',
                     help='log times from /clock instead of the system clock')
    rec.add_argument('--subscription-depth', type=_nonneg_int, default=1000, metavar='N',
                     help='keep-last depth of the subscriptions (default 1000)')
    rec.add_argument('--node-name', default='ampsphere_recorder',
                     help='name of the recorder node (default ampsphere_recorder)')
    rec.add_argument('--custom-data', nargs='+', type=_key_value, default=[],
                     metavar='KEY=VALUE', help='store these pairs in metadata custom_data')
    rec.add_argument('--fsync', action='store_true',
                     help='fsync every flushed chunk (survives power loss; slower)')
    rec.add_argument('--max-cache-size', type=_nonneg_int, default=None,
                     help=argparse.SUPPRESS)  # accepted, ros2 bag spelling; no cache here


def _add_play(sub):
    """``play``: ros2 bag play's options."""
    play = sub.add_parser('play', help='play a bag back (ros2 bag play)',
                          description='Republish the messages of a bag with their recorded '
                                      'timing and QoS.', epilog=_PLAY_EPILOG,
                          formatter_class=argparse.RawDescriptionHelpFormatter)
    play.add_argument('bag', help='bag directory, its metadata.yaml, or one .mcap file')
    play.add_argument('-r', '--rate', type=_pos_float, default=1.0,
                      help='playback speed factor (default 1)')
    play.add_argument('-l', '--loop', action='store_true', help='play the bag again and again')
    play.add_argument('--start-offset', type=_nonneg_float, default=0.0, metavar='S',
                      help='start this many seconds into the bag')
    play.add_argument('-d', '--delay', type=_nonneg_float, default=0.0, metavar='S',
                      help='wait this long before the first message (subscribers can match)')
    play.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                      help='play only these topics')
    play.add_argument('-e', '--regex', default=None, help='play topics matching this regex')
    play.add_argument('-x', '--exclude-regex', '--exclude', dest='exclude_regex',
                      default=None, help='do not play topics matching this regex')
    play.add_argument('-m', '--remap', '--remap-topics', dest='remap', nargs='+',
                      action='extend', default=[], metavar='FROM:=TO',
                      help='publish topic FROM as TO (repeatable)')
    play.add_argument('--clock', nargs='?', type=_pos_float, const=40.0, default=0.0,
                      metavar='HZ', help='publish /clock with the bag time (default 40 Hz)')
    play.add_argument('-p', '--start-paused', action='store_true',
                      help='start paused (resume with the ~/resume service)')
    play.add_argument('--wait-for-subscribers', type=_nonneg_int, default=0, metavar='N',
                      help='before playing, wait until every topic has N subscribers')
    play.add_argument('--wait-for-all-acked', type=int, default=1000, metavar='MS',
                      help='at the end, wait up to MS for reliable subscribers to acknowledge '
                           '(default 1000; 0: forever, < 0: do not wait)')
    play.add_argument('--stats', default=None, metavar='FILE',
                      help='write the timing of the playback (lateness p50/p99 ...) as JSON')
    play.add_argument('--node-name', default='ampsphere_player',
                      help='name of the player node (default ampsphere_player)')
    play.add_argument('--disable-keyboard-controls', action='store_true',
                      help=argparse.SUPPRESS)  # ros2 bag spelling; there are none here


def _add_file_commands(sub):
    """``info``, ``export`` and ``recover``: commands on a bag's files."""
    info = sub.add_parser('info', help='summary of a bag (ros2 bag info)',
                          description='Print the summary of a bag.')
    info.add_argument('bag', help='bag directory, its metadata.yaml, or one .mcap file')
    info.add_argument('--json', action='store_true', help='print it as JSON')

    exp = sub.add_parser('export', help='one topic to CSV',
                         description='Write the messages of one topic to a CSV file (one row '
                                     'per message, fields flattened).')
    exp.add_argument('bag', help='bag directory, its metadata.yaml, or one .mcap file')
    exp.add_argument('--topic', required=True, help='topic to export')
    exp.add_argument('--csv', required=True, metavar='FILE', help='CSV file to write')
    exp.add_argument('--start', type=_nonneg_float, default=None, metavar='S',
                     help='only messages from S seconds after the bag start')
    exp.add_argument('--end', type=_nonneg_float, default=None, metavar='S',
                     help='only messages before S seconds after the bag start')

    rcv = sub.add_parser('recover', help='repair a bag of a killed recorder, in place',
                         description='Make the files of a killed recording complete (indexes, '
                                     'summary) and rebuild metadata.yaml.')
    rcv.add_argument('bag', help='bag directory or one .mcap file')


def _add_analyze(sub):
    """``analyze``: plots and summary.json of a run."""
    ana = sub.add_parser('analyze', help='plots and summary.json of an AmpSphere run',
                         description='Write PNG plots and summary.json of a run.')
    ana.add_argument('bag', help='bag directory, its metadata.yaml, or one .mcap file')
    ana.add_argument('--out', required=True, metavar='DIR', help='output directory')
    ana.add_argument('--namespace', default='/ampsphere',
                     help='namespace of the robot topics (default /ampsphere)')
    ana.add_argument('--all-robots', action='store_true',
                     help='every robot of the bag (each namespace NS with a NS/state topic), '
                          'each into DIR/NAME/')
    ana.add_argument('--threshold', type=_nonneg_float, default=0.4, metavar='M_PER_S',
                     help='report when the speed first reaches this (default 0.4 m/s)')
    ana.add_argument('--steady-fraction', type=_pos_float, default=0.2, metavar='F',
                     help='steady speed = mean over this last fraction of the run (0.2)')
    ana.add_argument('--topic', dest='topic_overrides', nargs='+', type=_key_value,
                     default=[], metavar='KEY=TOPIC',
                     help='use another topic for state, odom, esc_roll, esc_spin, receiver')
    ana.add_argument('--max-points', type=_nonneg_int, default=4000,
                     help='points per plotted line at most (default 4000)')


def _add_viz(sub):
    """``viz``: the companion scene MCAP of a run."""
    viz = sub.add_parser(
        'viz', help='add the 3D scene of a recorded run (a companion MCAP for Foxglove)',
        description='Write the 3D scene and transforms of the run in BAG (from its '
        'ampsphere_msgs/RobotState topic) to BAG/viz/<name>_scene.mcap; open it in Foxglove '
        "together with the bag's .mcap. The bag itself is not changed.")
    viz.add_argument('bag', help='bag directory')
    viz.add_argument('-o', '--output', default=None,
                     help='companion file (default BAG/viz/<name>_scene.mcap)')
    viz.add_argument('--topic', default=None,
                     help="RobotState topic (default: every one; several, a fleet's "
                     '/NAME/state, each robot in its colour with its name)')
    viz.add_argument('--rate', type=_pos_float, default=20.0,
                     help='[Hz] of log time, transforms (default 20)')
    viz.add_argument('--entity-rate', type=_pos_float, default=2.0,
                     help='[Hz] robot entities and trail (default 2)')
    viz.add_argument('--world-rate', type=_pos_float, default=1.0,
                     help='[Hz] ground and water (default 1)')
    viz.add_argument('--world', default='', help="world to draw (default: the run's medium)")
    viz.add_argument('--trail', type=_pos_float, default=30.0, help='[s] trail length')


# -- commands --------------------------------------------------------------------------------

def _ros_init(prog, ros_args):
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(args=[prog] + list(ros_args), context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    return context


def _compression(args, prog):
    choice = args.compression
    if choice is None and args.compression_format is not None:
        choice = args.compression_format or 'none'
    if choice is None and args.storage_preset_profile is not None:
        choice = PRESETS[args.storage_preset_profile]
    if args.compression_mode in ('file', 'message'):
        _say(prog, f'note: --compression-mode {args.compression_mode}: compressing MCAP chunks '
                   'instead (readable by Foxglove and rosbag2)')
    return choice or 'zstd'


def cmd_record(args, prog, ros_args):
    import rclpy
    from rclpy.parameter import Parameter

    from .record_node import output_path, Recorder
    from .ros.util import StopFlag
    from .topics import TopicSelector
    from .writer import BagWriter, DEFAULT_MAX_INDEX_BYTES

    selector = TopicSelector(args.topics, all_topics=args.all, regex=args.regex,
                             exclude_regex=args.exclude_regex,
                             exclude_topics=args.exclude_topics, topic_types=args.topic_types,
                             exclude_topic_types=args.exclude_topic_types,
                             include_hidden=args.include_hidden_topics)
    if args.subscription_depth <= 0:
        raise BagError('--subscription-depth must be > 0')
    compression = _compression(args, prog)
    path = output_path(args.output)
    stop = StopFlag().install()
    writer = BagWriter(path, max_bag_size=args.max_bag_size,
                       max_bag_duration=args.max_bag_duration,
                       max_index_bytes=args.max_index_memory or DEFAULT_MAX_INDEX_BYTES,
                       compression=compression,
                       flush_interval=0.5, metadata_interval=1.0, fsync=args.fsync,
                       custom_data=dict(args.custom_data))
    context = node = recorder = None
    started = time.monotonic()
    try:
        context = _ros_init(prog, ros_args)
        overrides = [Parameter('use_sim_time', value=True)] if args.use_sim_time else []
        node = rclpy.create_node(args.node_name, context=context, enable_rosout=False,
                                 start_parameter_services=False,
                                 parameter_overrides=overrides)
        recorder = Recorder(node, writer, selector, polling_interval=args.polling_interval / 1e3,
                            depth=args.subscription_depth, use_sim_time=args.use_sim_time,
                            include_unpublished=args.include_unpublished_topics,
                            discovery=not args.no_discovery,
                            announce=lambda text: _say(prog, text))
        _say(prog, f'Recording to {path} (compression {compression}); Ctrl-C to stop')
        recorder.run(stop)
    finally:
        missing = recorder.missing() if recorder is not None else []
        writer.close()
        if recorder is not None:
            recorder.close()
        if node is not None:
            node.destroy_node()
        if context is not None:
            rclpy.try_shutdown(context=context)
        stop.restore()
    counts = writer.metadata()['topics_with_message_count']
    total = sum(t['message_count'] for t in counts)
    per_topic = ', '.join(f'{t["topic_metadata"]["name"]} {t["message_count"]}' for t in counts)
    if missing:
        _say(prog, 'warning: never appeared: ' + ', '.join(missing))
    print(f'Recorded {total} messages in {time.monotonic() - started:.1f} s to {path} '
          f'({len(writer.files)} file(s)): {per_topic or "no topics"}', flush=True)
    return 0


def cmd_play(args, prog, ros_args):
    import rclpy
    from rclpy.duration import Duration

    from .play_node import make_player, PlayNode
    from .reader import BagReader
    from .ros.util import StopFlag

    reader = BagReader(args.bag)
    if not reader.message_count:
        raise BagError(f'{args.bag}: the bag has no messages')
    player = make_player(reader, rate=args.rate, loop=args.loop,
                         start_offset=args.start_offset, topics=args.topics, regex=args.regex,
                         exclude_regex=args.exclude_regex, remaps=args.remap,
                         clock_rate=args.clock, start_paused=args.start_paused)
    stop = StopFlag().install()
    context = node = play = None
    finished = False
    try:
        context = _ros_init(prog, ros_args)
        node = rclpy.create_node(args.node_name, context=context,
                                 start_parameter_services=False)
        play = PlayNode(node, player)
        if args.wait_for_subscribers:
            _say(prog, f'waiting for {args.wait_for_subscribers} subscriber(s) per topic')
            play.wait_for_subscribers(args.wait_for_subscribers, stop)
        if not stop:
            _say(prog, f'Playing {reader.path} ({len(play.publishers)} topic(s), rate '
                       f'{args.rate:g}{", paused" if args.start_paused else ""})')
            play.start(args.delay)
            finished = play.run(stop)
        if finished and args.wait_for_all_acked >= 0:
            timeout = Duration(seconds=-1) if args.wait_for_all_acked == 0 else \
                Duration(nanoseconds=args.wait_for_all_acked * 1_000_000)
            for pub in play.publishers.values():
                if stop:
                    break
                if pub.qos_profile.reliability.name == 'RELIABLE':
                    pub.wait_for_all_acked(timeout)
    finally:
        if play is not None:
            play.close()
        if node is not None:
            node.destroy_node()
        if context is not None:
            rclpy.try_shutdown(context=context)
        stop.restore()
    summary = play.stats.summary()
    summary['published'] = dict(play.published)
    summary['finished'] = finished
    summary['rate'] = args.rate
    if args.stats:
        try:
            with open(args.stats, 'w', encoding='utf-8') as stream:
                json.dump(summary, stream, indent=2)
                stream.write('\n')
        except OSError as err:
            raise BagError(f'cannot write {args.stats}: {err.strerror}') from None
    late = summary['lateness_ms']
    timing = f'; lateness p50 {late["p50"]:.3f} ms, p99 {late["p99"]:.3f} ms' \
        if late['p50'] is not None else ''
    print(f'Played {summary["messages"]} messages'
          f'{"" if finished else " (stopped)"}{timing}', flush=True)
    return 0


def cmd_info(args, prog, ros_args):
    from .info import info_dict, info_text
    from .reader import BagReader

    reader = BagReader(args.bag)
    if args.json:
        print(json.dumps(info_dict(reader), indent=2))
    else:
        print(info_text(reader, with_warnings=False))
    return 0


def cmd_export(args, prog, ros_args):
    from .export import export_csv
    from .reader import BagReader

    reader = BagReader(args.bag)
    t0 = reader.start_ns or 0
    start = None if args.start is None else t0 + int(round(args.start * 1e9))
    end = None if args.end is None else t0 + int(round(args.end * 1e9))
    if start is not None and end is not None and end <= start:
        raise BagError('--end must be after --start')
    count = export_csv(reader, args.topic, args.csv, start_ns=start, end_ns=end)
    print(f'Wrote {count} rows of {args.topic} to {args.csv}')
    return 0


def cmd_recover(args, prog, ros_args):
    from .recover import recover_bag

    report = recover_bag(args.bag)
    print(report.summary())
    if not report.message_count:
        raise BagError(f'{args.bag}: no messages could be recovered')
    return 0


def cmd_analyze(args, prog, ros_args):
    from .analyze import analyze

    if args.steady_fraction > 1:
        raise BagError('--steady-fraction must be in (0, 1]')
    if args.max_points < 2:
        raise BagError('--max-points must be >= 2')
    if args.all_robots:
        from .analyze import robot_namespaces
        from .reader import open_bag
        found = robot_namespaces(open_bag(args.bag).topics)
        if not found:
            raise BagError(f'{args.bag}: no robot in the bag (no NS/state topic of '
                           'ampsphere_msgs/msg/RobotState)')
        for ns in found:
            summary = analyze(args.bag, os.path.join(args.out, ns.strip('/').replace('/', '_')),
                              namespace=ns, topics=dict(args.topic_overrides) or None,
                              max_points=args.max_points, speed_threshold=args.threshold,
                              steady_fraction=args.steady_fraction)
            print(f'{ns}: wrote {len(summary["plots"])} plot(s) and summary.json to '
                  f'{os.path.abspath(os.path.join(args.out, ns.strip("/").replace("/", "_")))}')
        return 0
    summary = analyze(args.bag, args.out, namespace=args.namespace,
                      topics=dict(args.topic_overrides) or None, max_points=args.max_points,
                      speed_threshold=args.threshold, steady_fraction=args.steady_fraction)
    if not summary['plots']:
        _say(prog, 'warning: none of the analysed topics is in the bag ('
                   + ', '.join(summary['topics_missing']) + ')')
    print(f'Wrote {len(summary["plots"])} plot(s) and summary.json to '
          f'{os.path.abspath(args.out)}')
    return 0


def cmd_viz(args, prog, ros_args):
    # Provided by ampsphere_view when it is installed (it depends on this package, not the
    # other way round: a lookup by name, no dependency cycle).
    import importlib
    try:
        write_viz = importlib.import_module('ampsphere_view.viz').write_viz
    except ImportError as exc:
        raise BagError(f'bag viz needs the ampsphere_view package ({exc})') from None
    path, counts = write_viz(args.bag, args.output, topic=args.topic, rate=args.rate,
                             entity_rate=args.entity_rate, world_rate=args.world_rate,
                             world=args.world,
                             trail_seconds=args.trail)
    print(f'Wrote {sum(counts.values())} scene messages to {path}; open it in Foxglove '
          "together with the bag's .mcap file(s)")
    return 0


COMMANDS = {'record': cmd_record, 'play': cmd_play, 'info': cmd_info, 'export': cmd_export,
            'recover': cmd_recover, 'analyze': cmd_analyze, 'viz': cmd_viz}


def main(argv=None, prog='ampsphere bag'):
    """Run one bag command; return the exit status."""
    from .ros.util import split_ros_args

    argv = sys.argv[1:] if argv is None else list(argv)
    own, ros_args = split_ros_args(argv)
    parser = build_parser(prog)
    args = parser.parse_args(own)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    cmd_prog = f'{prog} {args.command}'
    _setup_logging(cmd_prog)
    try:
        return COMMANDS[args.command](args, cmd_prog, ros_args)
    except BagError as err:
        sys.stderr.write(f'{cmd_prog}: error: {err}\n')
    except OSError as err:
        where = f'{err.filename}: ' if getattr(err, 'filename', None) else ''
        sys.stderr.write(f'{cmd_prog}: error: {where}{err.strerror or err}\n')
    except KeyboardInterrupt:
        return 130
    except Exception as err:  # noqa: BLE001 - a one-line report instead of a traceback
        if os.environ.get('AMPSPHERE_BAG_DEBUG'):
            raise
        text = ' '.join(str(err).split())
        sys.stderr.write(f'{cmd_prog}: error: internal error ({type(err).__name__}: {text}); '
                         'set AMPSPHERE_BAG_DEBUG=1 for the traceback\n')
    return 1


def record_entry():
    """``ros2 run ampsphere_bag record ...``."""
    sys.exit(main(['record'] + sys.argv[1:], prog='ros2 run ampsphere_bag'))


def play_entry():
    """``ros2 run ampsphere_bag play ...``."""
    sys.exit(main(['play'] + sys.argv[1:], prog='ros2 run ampsphere_bag'))
