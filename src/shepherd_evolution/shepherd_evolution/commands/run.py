"""`shepherd run`: one trial through the distributed ROS 2 node graph, in lockstep.

Starts `sim_node` and the controllers (one `controller_container`, or one `controller_node`
process per shepherd) as child processes, waits until the graph is connected, resets the
world to the seed, runs the trial with the `simulate_steps` action (progress bar on stderr)
and prints the success rate, the sheep in the goal region, the fitness, ticks/s and the
missed deadlines. `--snapshot` draws frames from the `world_state` messages; `--record`
runs `shepherd record FILE --stop-on trial_result` alongside. Every child is stopped at the
end, on an error and on Ctrl-C (exit status 130) or SIGTERM.
"""
from __future__ import annotations

import os
from pathlib import Path
import sys
import tempfile
import time

from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ConfigError, ShepherdError

from .record import STOP_DRAIN_MAX
from ..scenario_args import add_scenario_arguments, scenario_from_args

FRAMES = 6                    # snapshot panels
# option -> the option without which it would do nothing
_NEEDS = {'frames': 'snapshot', 'frame_step': 'animate', 'fps': 'animate', 'trail': 'animate'}


def _sim_default(name):
    """Return the sim node's default of a setting (SimNodeConfig, the one source)."""
    from shepherd_sim.ros_params import SimNodeConfig
    return SimNodeConfig.__dataclass_fields__[name].default


def add_arguments(parser):
    add_scenario_arguments(parser)
    g = parser.add_argument_group('trial')
    g.add_argument('--controller', default='table1', metavar='NAME|FILE',
                   help='preset (table1, extended, strombom, strombom_arc, ...) or controller '
                        'YAML file (default: table1); a computing kind (strombom) observes '
                        'the world_state topic')
    g.add_argument('--seed', type=int, default=0, help='seed of the trial (default: 0)')
    g.add_argument('--engine', choices=ENGINES, default='fast',
                   help='physics engine of the sim node (default: fast)')
    g = parser.add_argument_group('node graph')
    g.add_argument('--processes', choices=('container', 'separate'), default='container',
                   help='controllers in one controller_container process, or one '
                        'controller_node process per shepherd (default: container)')
    g.add_argument('--sensing', choices=('direct', 'camera'), default='direct',
                   help='direct: the sim sends each reading; camera: it sends camera images '
                        'and a line_of_sight_node per shepherd classifies them (default: '
                        'direct)')
    g.add_argument('--timeout', type=float, default=None, metavar='S',
                   help='lockstep: warn after S wall-clock s without every command of a tick '
                        f"(default: the sim node's, {_sim_default('timeout'):g})")
    g.add_argument('--lost-after', type=float, default=None, metavar='S',
                   help='lockstep: declare a shepherd lost after S s without its command; only '
                        f"then is a deadline missed (default: the sim node's, "
                        f"{_sim_default('lost_after'):g})")
    g.add_argument('--namespace', default='', metavar='NS',
                   help='namespace of the sim node (default: the root)')
    g.add_argument('--domain-id', type=int, default=None, metavar='N',
                   help='ROS domain id of the whole graph (default: ROS_DOMAIN_ID)')
    g.add_argument('--startup-timeout', type=float, default=60.0, metavar='S',
                   help='wait this long at most for the graph to come up (default: 60)')
    g.add_argument('--log-dir', default=None, metavar='DIR',
                   help='keep the node logs here (default: a temporary directory)')
    g.add_argument('--verbose', action='store_true',
                   help="show the nodes' output instead of logging it")
    g = parser.add_argument_group('output')
    g.add_argument('--record', default=None, metavar='FILE.mcap',
                   help='record every topic of the trial to an MCAP bag (shepherd record)')
    g.add_argument('--recorder-lead', type=int, default=None, metavar='N',
                   help='lockstep: hold the trial while the recorder is more than N ticks '
                        "behind; 0 = never wait (default: the sim node's, 10)")
    g.add_argument('--snapshot', default=None, metavar='FILE.png',
                   help='draw snapshots of the trial')
    g.add_argument('--frames', type=int, default=None,
                   help=f'with --snapshot: panels, evenly spaced in time (default: {FRAMES})')
    from ..recording.live_view import add_live_arguments
    add_live_arguments(g)
    from ..recording.animation import add_animation_arguments
    add_animation_arguments(g)


def _flag(dest: str) -> str:
    return '--' + dest.replace('_', '-')


def _check(args):
    for dest, needed in _NEEDS.items():
        if getattr(args, dest, None) is not None and getattr(args, needed) is None:
            value = getattr(args, dest)
            raise ConfigError(f'{_flag(dest)} {value:g} needs {_flag(needed)} (without it '
                              f'{_flag(dest)} does nothing)')
    if args.verbose and args.log_dir is not None:
        raise ConfigError(f'--log-dir {args.log_dir} does nothing with --verbose (the nodes '
                          'write to the terminal then)')
    if args.frames is None:
        args.frames = FRAMES
    if args.timeout is not None and not args.timeout > 0:
        raise ConfigError(f'--timeout {args.timeout} must be > 0')
    if args.lost_after is not None and not args.lost_after > 0:
        raise ConfigError(f'--lost-after {args.lost_after} must be > 0')
    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        raise ConfigError(f'--domain-id {args.domain_id} must be in 0..232')
    if args.seed < 0:
        raise ConfigError(f'--seed {args.seed} must be >= 0')
    if args.frames < 1:
        raise ConfigError(f'--frames {args.frames} must be >= 1')
    if args.record is not None and not args.record.endswith('.mcap'):
        raise ConfigError(f'--record {args.record!r}: the bag file name must end in .mcap')
    if args.recorder_lead is not None and not 0 <= args.recorder_lead <= 500:
        raise ConfigError(f'--recorder-lead {args.recorder_lead} must be in 0..500')
    if not args.startup_timeout > 0:
        raise ConfigError(f'--startup-timeout {args.startup_timeout} must be > 0')


def _controller_spec(spec: str) -> str:
    """Return a preset name as is, a file as an absolute path (the nodes run elsewhere)."""
    from shepherd_controller.presets import preset_names
    return spec if spec in preset_names() else str(Path(spec).resolve())


def run(args) -> int:
    _check(args)
    from ..recording.animation import AnimationOptions
    from ..recording.live_view import LiveOptions
    live, animated = LiveOptions.from_args(args), AnimationOptions.from_args(args, args.animate)
    from shepherd_controller.presets import load_controller
    from shepherd_sim import ros_params

    controller = load_controller(args.controller)
    scenario = scenario_from_args(args, controller.sensor_states)
    camera = args.sensing == 'camera'
    if camera and scenario.sensor_noise > 0:
        raise ConfigError(f'--noise {scenario.sensor_noise:g}: camera images are noise-free; '
                          'sensor noise needs --sensing direct')
    settings = ros_params.SimNodeConfig(engine=args.engine, seed=args.seed, mode='lockstep',
                                        autostart=False, sensing=args.sensing,
                                        **({} if args.timeout is None
                                           else {'timeout': args.timeout}),
                                        **({} if args.lost_after is None
                                           else {'lost_after': args.lost_after}),
                                        **({} if args.recorder_lead is None
                                           else {'recorder_lead': args.recorder_lead}))
    m = scenario.n_shepherds
    print(f'shepherd run: {m} shepherds, {scenario.n_sheep} sheep, controller '
          f'{controller.name or args.controller}, seed {args.seed}, {scenario.ticks} ticks '
          f'({scenario.duration:g} s), lockstep, {"camera sensing, " if camera else ""}'
          f'controllers in '
          f'{"one container" if args.processes == "container" else f"{m} processes"}',
          flush=True)

    from ..recording import animation
    try:
        result, seconds, states = _run_graph(args, scenario, settings, m, live, animated)
    except ShepherdError as exc:
        if not args.record:
            raise
        raise ShepherdError(f'{exc}; {_salvage(args.record)}') from None
    _report(result, seconds)
    if args.snapshot:
        _snapshot(args.snapshot, snapshot_states(states, scenario.ticks, args.frames),
                  scenario, args.seed, result)
    if animated is not None:
        animation.from_run(animated, states, scenario, result, args.controller, args.seed)
    if args.record:
        _check_recording(args.record, args.namespace, result.trial, settings)
        print(f'recorded: {args.record}')
    return 0


def _run_graph(args, scenario, settings, m, live_options, animation_options):
    """Bring the graph up, run the trial, stop every node: (result, seconds, states)."""
    from shepherd_sim import ros_params

    from .. import bringup
    from ..recording import animation, live_view
    camera = settings.sensing == 'camera'
    env = dict(os.environ)
    if args.domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(args.domain_id)
    animated = animation.keep_ticks(animation_options, scenario)
    with bringup.exit_on_signals(), live_view.open_live(live_options, scenario) as live, \
            tempfile.TemporaryDirectory(prefix='shepherd-run-') as tmp, \
            bringup.Bringup(env, log_dir=args.log_dir, echo=args.verbose) as graph:
        params_file = Path(tmp) / 'sim.yaml'
        params_file.write_text(ros_params.params_yaml(scenario, settings, node_key='/**'))
        graph.start('sim_node', bringup.sim_command(args.namespace, params_file=params_file))
        for name, argv in bringup.controller_commands(
                args.processes, m, args.namespace, {'controller': _controller_spec(
                    args.controller), 'seed': args.seed},
                _sensing_params(settings, scenario) if camera else None):
            graph.start(name, argv)
        if args.record:
            argv = ['shepherd', 'record', args.record, '--stop-on', 'trial_result']
            if args.domain_id is not None:
                argv += ['--domain-id', str(args.domain_id)]
            graph.start('recorder', argv, ends=(0, 1))   # 1: incomplete, _check_recording
        frames = set(_frame_ticks(scenario.ticks, args.frames)) if args.snapshot else set()
        client = bringup.SimClient(args.namespace, args.domain_id,
                                   keep=lambda t: t in frames or animated(t), check=graph.check)
        try:
            client.wait_ready(m, args.startup_timeout, recorder=bool(args.record), camera=camera)
            live.attach(client, _trial_topics(args.namespace, scenario, settings))
            reply = client.reset(args.seed)
            if not reply.success:
                raise ShepherdError(f'reset_world failed: {reply.message}')
            result, seconds = _trial(client, scenario.ticks)
            live.finish(client, bringup.topic(args.namespace, 'trial_result'))
            if args.record:
                _finish_recording(graph)
        finally:
            client.close()
    return result, seconds, client.states


def _trial_topics(namespace, scenario, settings) -> list[str]:
    """List the topics every trial of this graph publishes (a complete recording's)."""
    from ..bringup import absolute
    from ..recording import completeness
    return list(completeness.expected_counts(absolute(namespace), scenario.n_shepherds,
                                             scenario.ticks, clock_topic=settings.clock_topic,
                                             publish_every=settings.publish_every))


def _salvage(path) -> str:
    """Make what a failed run recorded readable; say what the bag holds (one phrase)."""
    from ..recording.bag_format import BagError
    from ..recording.reader import bag_info, recover
    if not Path(path).is_file():
        return f'nothing was recorded to {path}'
    try:
        kept = recover(path)
        count = bag_info(path).message_count if kept < 0 else kept
    except BagError as exc:
        return f'nothing readable was recorded ({exc})'
    return f'{path} holds the {count} messages recorded until then'


def _check_recording(path, namespace, trial, settings):
    """Raise ShepherdError naming every topic of which the bag lacks ticks of the trial."""
    from ..bringup import absolute
    from ..recording import completeness
    from ..recording.reader import bag_info
    ns = absolute(namespace)
    expected = completeness.expected_ticks(ns, trial.n_shepherds, trial.ticks,
                                           clock_topic=settings.clock_topic,
                                           publish_every=settings.publish_every,
                                           camera=settings.sensing == 'camera')
    lost = completeness.lost_ticks(completeness.bag_stamps(path, expected), expected,
                                   trial.sim_time / trial.ticks)
    result = bag_info(path).topics.get(completeness.result_topic(ns))
    if result is None or result.count < 1:
        lost.append((completeness.result_topic(ns), [trial.ticks], 1))
    if lost:
        raise ShepherdError(f'the recording {path} is incomplete: {completeness.describe(lost)}')


def _sensing_params(settings, scenario) -> dict:
    """line_of_sight_node parameters matching the sim's cameras: the sensor's cone."""
    from shepherd_controller.line_of_sight_node import sim_params
    return sim_params(settings.camera, scenario)


def _frame_ticks(ticks, count):
    from ..recording.snapshot import frame_ticks
    return frame_ticks(ticks, count)


def snapshot_states(states: dict, ticks: int, count: int) -> dict:
    """Return the kept states at the --frames snapshot ticks (--animate keeps more)."""
    return {t: states[t] for t in _frame_ticks(ticks, count) if t in states}


def _trial(client, ticks):
    from tqdm import tqdm
    bar = tqdm(total=ticks, unit='tick', desc='trial', file=sys.stderr, mininterval=0.2,
               dynamic_ncols=True, leave=False)

    def feedback(fb):
        bar.update(int(fb.tick) - bar.n)
        bar.set_postfix(missed=int(fb.missed_deadlines), refresh=False)

    t0 = time.monotonic()
    try:
        result = client.simulate(0, feedback=feedback)
    except BaseException:
        client.cancel(timeout=2.0)
        raise
    finally:
        bar.close()
    seconds = time.monotonic() - t0
    if not result.success:
        raise ShepherdError(f'the trial did not finish: {result.message}')
    return result, seconds


def _finish_recording(graph, timeout=STOP_DRAIN_MAX + 10.0):
    """Let `shepherd record` stop by itself on the TrialResult; stop it after `timeout`."""
    child = graph.children['recorder']
    deadline = time.monotonic() + timeout
    while child.alive() and time.monotonic() < deadline:
        time.sleep(0.05)
    if child.alive():
        graph.stop('recorder')
    if child.popen.returncode not in (0, 1):  # 1: incomplete, which _check_recording details
        raise ShepherdError(f'shepherd record failed (exit {child.popen.returncode}): '
                            f'{child.tail()}')


def _report(result, seconds):
    trial = result.trial
    rate = trial.ticks / seconds if seconds > 0 else float('inf')
    speedup = trial.sim_time / seconds if seconds > 0 else float('inf')
    print(f'success rate {100 * trial.success_rate:.1f} % ({trial.sheep_in_goal} of '
          f'{trial.n_sheep} sheep in the goal region)')
    print(f'fitness F = {trial.fitness:.6g} (Eq. 6, lower is better)')
    print(f'{trial.ticks} ticks in {seconds:.2f} s: {rate:.1f} ticks/s ({speedup:.1f}x real time)')
    missing = f' ({", ".join(trial.missing_robots)})' if trial.missing_robots else ''
    print(f'missed deadlines {trial.missed_deadlines}{missing}')


def _snapshot(path, states, scenario, seed, result):
    from shepherd_sim.conversions import world_state_arrays

    from ..recording.snapshot import draw_snapshots
    frames = []
    for tick in sorted(states):
        pos, theta, goal = world_state_arrays(states[tick])
        frames.append((states[tick].sim_time, pos, theta, goal))
    if not frames:
        raise ShepherdError('no world_state message was received; no snapshot drawn')
    trial = result.trial
    draw_snapshots(frames, scenario.n_shepherds, scenario.goal_radius,
                   scenario.goal_region_radius, path,
                   title=f'{scenario.n_shepherds} shepherds, {scenario.n_sheep} sheep, seed '
                         f'{seed}: {100 * trial.success_rate:.0f} % in the goal region')
    print(f'snapshot: {path}')
