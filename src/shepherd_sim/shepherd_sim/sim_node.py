"""The simulator node: one shepherding world, stepped in lockstep with the controller nodes.

Each tick k the node publishes every shepherd's reading on `shepherd_<i>/line_of_sight` and
advances the world once all m answers for tick k have arrived on `shepherd_<i>/wheel_cmd`
(mode `lockstep`: it waits for every answer, warns after `timeout`, and only after
`lost_after` declares the silent robots lost, which then keep their last command or stop), or
on a wall timer with whatever commands came in (mode `realtime`). With `sensing: camera` it
publishes each shepherd's camera image on `shepherd_<i>/camera/image_raw` instead of the
reading (`shepherd_sim.camera`); a `line_of_sight_node` per robot turns it into the reading.
It runs only when asked to: the `simulate_steps` action, the `step_world` service, `pause`
with data=false, or `autostart`. In lockstep it also waits for every recorder that reports
on `/recorder_progress` (shepherd record, the evolution node's recordings): tick k goes out
only when each of them has written the trial's per-tick messages up to tick k -
`recorder_lead` (`shepherd_sim.recorder_gate`); a recorder that holds it for `lost_after` s
is declared lost.
Parameters: `shepherd_sim.ros_params`; messages: `shepherd_sim.conversions`.

Bad input never ends the node: every value is checked where it enters (a refusal names it),
and an unexpected exception in a service, action, parameter, timer or topic callback is
logged once and becomes a refusal (success false, with the message). reset_world builds the
new world on a worker thread, so a large reset never blocks the executor.
"""
from __future__ import annotations

import concurrent.futures
from dataclasses import dataclass
import inspect
import math
import sys
import threading
import time

from geometry_msgs.msg import PoseArray
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Image
from shepherd_msgs.action import SimulateSteps
from shepherd_msgs.msg import LineOfSight, RecorderProgress, TrialResult, WheelCommand, WorldState
from shepherd_msgs.srv import ResetWorld, StepWorld
from std_srvs.srv import SetBool
from visualization_msgs.msg import MarkerArray

from . import conversions as conv
from . import ros_params
from .camera import Camera
from .errors import ConfigError
from .node_main import run_nodes
from .recorder_gate import RecorderGate
from .world import World

FEEDBACK_PERIOD = 0.1  # s (wall clock) between SimulateSteps feedback messages
RESULT_TIMEOUT = 10.0  # s a finished goal's result is kept for late clients (rclpy: 900)
WARN_PERIOD = 1.0      # s (wall clock) between warnings about the same kind of problem
RECORDER_CHECK = 0.5   # s (wall clock) between graph checks for recorders gone while holding


@dataclass
class _Run:
    """A request to advance the world up to tick `target`."""

    target: int
    future: Future
    goal_handle: object = None   # SimulateSteps goal: gets feedback, may be canceled
    ignore_pause: bool = False   # step_world steps a paused world
    started: bool = True         # False while waiting for the controllers at tick 0
    discovery_deadline: float = 0.0
    canceled: bool = False
    last_feedback: float = 0.0


@dataclass
class _Steps:
    """step_world on a paused run: advance it to tick `target`, then pause again."""

    target: int
    future: Future


@dataclass
class _Build:
    """A world that reset_world builds on a worker thread; `done` resolves when it is ready."""

    work: concurrent.futures.Future
    done: Future


def one_line(exc: BaseException) -> str:
    """Return an exception as one line: its type and message."""
    return f'{type(exc).__name__}: {" ".join(str(exc).split())}'


class SimNode(Node):
    """Wraps `shepherd_sim.world.World` (see the module docstring)."""

    def __init__(self):
        super().__init__('sim_node')
        ros_params.declare(self)
        ros_params.check_overrides(self)
        self._settings, scenario = ros_params.from_node(self)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._control = ReentrantCallbackGroup()  # services and action may await a run
        self._state_pub = self.create_publisher(WorldState, 'world_state', conv.STATE_QOS)
        self._result_pub = self.create_publisher(TrialResult, 'trial_result', conv.LATCHED_QOS)
        self._poses_pub = (self.create_publisher(PoseArray, 'shepherds/poses', conv.VIZ_QOS),
                           self.create_publisher(PoseArray, 'sheep/poses', conv.VIZ_QOS))
        self._markers_pub = self.create_publisher(MarkerArray, 'markers', conv.VIZ_QOS)
        self._clock_pub = None
        self._robots = []  # per shepherd: (line_of_sight or image publisher, wheel_cmd sub)
        self._sensing = None
        self._gate = RecorderGate(max(1, self._settings.recorder_lead))
        self._holding = False        # lockstep: the next tick waits for a recorder
        self._hold_start = 0.0
        self._hold_checked = 0.0
        self.create_subscription(RecorderProgress, conv.RECORDER_PROGRESS,
                                 self._guarded('recorder_progress', self._on_recorder_progress),
                                 conv.RECORDER_PROGRESS_QOS)
        self._camera = None
        self._serve(ResetWorld, 'reset_world', self._on_reset)
        self._serve(StepWorld, 'step_world', self._on_step_world)
        self._serve(SetBool, 'pause', self._on_pause)
        self._action = ActionServer(self, SimulateSteps, 'simulate_steps', self._execute,
                                    goal_callback=self._on_goal, cancel_callback=self._on_cancel,
                                    callback_group=self._control, result_timeout=RESULT_TIMEOUT)
        self._watchdog = None
        self._stepper = None
        self._run = None
        self._steps = None           # _Steps: step_world advancing a paused run
        self._build = None           # _Build: reset_world building the next world
        self._paused = False
        self._warned = {}
        self._install(World(scenario, self._settings.seed, self._settings.engine),
                      self._settings)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    # --- callbacks that never end the node ---------------------------------------------

    def _unexpected(self, where: str, exc: BaseException) -> str:
        """Log an unexpected exception of a callback once; return the refusal's message."""
        text = f'{where} failed: {one_line(exc)}'
        self.get_logger().error(text)
        return text

    def _serve(self, kind, name: str, handler):
        """Create service `name`; an exception in `handler` becomes a refusal."""
        async def callback(request, response):
            try:
                result = handler(request, response)
                return (await result) if inspect.isawaitable(result) else result
            except Exception as exc:
                response.success = False
                response.message = self._unexpected(name, exc)
                if hasattr(response, 'tick'):
                    response.tick = self._world.tick
                return response
        return self.create_service(kind, name, callback, callback_group=self._control)

    def _guarded(self, name: str, callback):
        """Wrap a topic callback: an exception is logged (throttled) and the message dropped."""
        def guarded(msg):
            try:
                callback(msg)
            except Exception as exc:
                self._warn(('unexpected', name), f'{name}: message dropped after {one_line(exc)}')
        return guarded

    def _guarded_timer(self, name: str, callback):
        """Wrap a timer callback: an exception is logged (throttled), the timer goes on."""
        def guarded():
            try:
                callback()
            except Exception as exc:
                self._warn(('unexpected', name), f'{name} failed: {one_line(exc)}')
        return guarded

    # --- building the world --------------------------------------------------------

    def _install(self, world, settings):
        """Make `world` the current trial; mode, engine and clock topic come from settings."""
        self._world = world
        self._mode = settings.mode
        m = world.n_shepherds
        self._set_sensing(settings, world)
        self._set_robots(m)
        self._holding = False
        self._cmd = np.zeros((m, 2))
        self._got = [False] * m      # a command for this tick arrived (lockstep: tick == k)
        self._n_got = 0
        self._waiting = False        # readings of this tick are out, answers awaited
        self._tick_start = 0.0       # monotonic time the readings of this tick went out
        self._lost = set()           # shepherds declared lost: waited for `timeout` only
        self._missed = 0
        self._missing = set()
        self._kinds = conv.agent_kinds(m, world.n_sheep)
        self._readings = world.readings()
        self._set_clock_topic(settings.clock_topic)
        self._watch_topics(settings)
        self._set_timers()
        self._publish_state(viz=True)
        if settings.autostart:
            self._start_run(0)

    def _set_sensing(self, settings, world):
        """Camera images or readings: rebuild the per-robot topics when that changes."""
        self._camera = (Camera(world.scenario, settings.camera)
                        if settings.sensing == 'camera' else None)
        wanted = (settings.sensing, settings.recorder_lead if settings.sensing == 'camera' else 0)
        if wanted != self._sensing:
            self._set_robots(0)
            self._sensing = wanted

    def _set_robots(self, m):
        while len(self._robots) > m:
            pub, sub = self._robots.pop()
            self.destroy_publisher(pub)
            self.destroy_subscription(sub)
        for i in range(len(self._robots), m):
            if self._sensing[0] == 'camera':
                pub = self.create_publisher(Image, conv.robot_topic(i, conv.CAMERA_IMAGE),
                                            conv.camera_qos(self._sensing[1]))
            else:
                pub = self.create_publisher(LineOfSight,
                                            conv.robot_topic(i, conv.LINE_OF_SIGHT),
                                            conv.LOCKSTEP_QOS)
            sub = self.create_subscription(
                WheelCommand, conv.robot_topic(i, conv.WHEEL_CMD),
                self._guarded(conv.robot_topic(i, conv.WHEEL_CMD),
                              lambda msg, i=i: self._on_wheel_cmd(i, msg)), conv.LOCKSTEP_QOS)
            self._robots.append((pub, sub))

    def _set_clock_topic(self, topic):
        if self._clock_pub is not None and self._clock_pub.topic_name != topic:
            self.destroy_publisher(self._clock_pub)
            self._clock_pub = None
        if topic and self._clock_pub is None:
            self._clock_pub = self.create_publisher(ClockMsg, topic, conv.STATE_QOS)

    def _watch_topics(self, settings):
        """Watch the per-tick topics whose recorders lockstep waits for (recorder_gate)."""
        self._lead = settings.recorder_lead
        self._gate.lead = max(1, settings.recorder_lead)
        self._gate.reset()
        self._reading_topics = [pub.topic_name for pub, _ in self._robots]
        self._cmd_topics = [sub.topic_name for _, sub in self._robots]
        # camera sensing: line_of_sight_node's reading of tick k precedes the command of tick k
        self._derived_topics = ([self.resolve_topic_name(conv.robot_topic(i, conv.LINE_OF_SIGHT))
                                 for i in range(len(self._robots))]
                                if self._camera is not None else [None] * len(self._robots))
        pubs = [self._state_pub, *self._poses_pub, self._markers_pub]
        if self._clock_pub is not None:
            pubs.append(self._clock_pub)
        self._gate.watch(self._reading_topics + self._cmd_topics
                         + [t for t in self._derived_topics if t] + [p.topic_name for p in pubs])

    def _set_timers(self):
        """(Re)create the deadline watchdog and, in realtime mode, the stepping timer."""
        s = self._settings
        for timer in (self._watchdog, self._stepper):
            if timer is not None:
                self.destroy_timer(timer)
        self._watchdog = self.create_timer(min(0.05, max(0.001, s.timeout / 10)),
                                           self._guarded_timer('watchdog', self._on_watchdog),
                                           clock=self._steady)
        self._stepper = None
        if self._mode == 'realtime':
            period = self._world.scenario.world.control_period / s.real_time_factor
            self._stepper = self.create_timer(
                period, self._guarded_timer('stepper', self._on_stepper), clock=self._steady)

    # --- stepping ------------------------------------------------------------------

    def _start_run(self, steps, ignore_pause=False, goal_handle=None):
        """Begin advancing `steps` ticks (0 = to the end): (future, '') or (None, reason)."""
        w = self._world
        if self._build is not None:
            return None, 'busy: reset_world is building a new trial'
        if self._run is not None:
            return None, f'busy: already running to tick {self._run.target}'
        if w.done:
            return None, f'the trial is over (tick {w.tick} of {w.ticks}); call reset_world'
        target = w.ticks if steps == 0 else min(w.ticks, w.tick + int(steps))
        run = _Run(target, Future(), goal_handle, ignore_pause)
        if w.tick == 0 and self._settings.discovery_timeout > 0 and not self._connected():
            run.started = False
            run.discovery_deadline = time.monotonic() + self._settings.discovery_timeout
        self._run = run
        if run.started and not self._halted():
            self._begin_tick()
        return run.future, ''

    def _halted(self):
        """Tell whether the current run waits for pause false (step_world steps it anyway)."""
        return self._paused and not self._run.ignore_pause and self._steps is None

    def _connected(self):
        return not self._unconnected()

    def _unconnected(self):
        """Names of the shepherds whose controller is not (yet) matched both ways."""
        out = []
        for i, (pub, sub) in enumerate(self._robots):
            publishers = (sub.get_publisher_count() if hasattr(sub, 'get_publisher_count')
                          else self.count_publishers(sub.topic_name))
            if pub.get_subscription_count() == 0 or publishers == 0:
                out.append(conv.robot_name(i))
        return out

    def _begin_tick(self):
        """Publish the readings of the current tick and wait for the answers.

        Lockstep with a recorder behind (recorder_gate): hold instead; a progress report or the
        watchdog begins the tick again.
        """
        w = self._world
        ns = conv.tick_ns(w.tick, w.scenario.world.control_period)
        if self._mode == 'lockstep' and self._lead > 0 and self._gate.behind(w.tick, ns):
            if not self._holding:
                self._holding = True
                self._hold_start = self._hold_checked = time.monotonic()
            return
        self._holding = False
        stamp = conv.time_msg(ns)
        for topic in self._reading_topics:
            self._gate.sent(topic, w.tick, ns)
        if self._camera is not None:
            encoding = self._camera.config.encoding
            for i, ((pub, _), pixels) in enumerate(zip(self._robots,
                                                       self._camera.render_world(w))):
                pub.publish(conv.image_msg(pixels, encoding, stamp,
                                           conv.robot_topic(i, 'camera')))
        else:
            for (pub, _), reading in zip(self._robots, self._readings.tolist()):
                pub.publish(conv.line_of_sight_msg(w.tick, reading, stamp))
        self._waiting = True
        self._tick_start = time.monotonic()
        if self._mode == 'lockstep' and self._n_got == len(self._robots):
            self._advance()  # every answer was already in (sent while the world was idle)

    def _on_wheel_cmd(self, i, msg):
        w = self._world
        if i >= len(self._robots):
            return
        fresh = msg.tick == w.tick if self._mode == 'lockstep' else msg.tick <= w.tick
        if not fresh:
            self._warn((i, 'tick'), f'{conv.robot_name(i)}: wheel command for tick {msg.tick} '
                       f'dropped (current tick {w.tick})')
            return
        left, right, problem = conv.check_command(msg.left, msg.right)
        if problem:
            dropped = left != left  # NaN
            self._warn((i, dropped), f'{conv.robot_name(i)}, tick {msg.tick}: {problem}')
            if dropped:
                return
        self._cmd[i, 0] = left
        self._cmd[i, 1] = right
        ns = msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec
        self._gate.sent(self._cmd_topics[i], msg.tick, ns)
        if self._derived_topics[i]:
            self._gate.sent(self._derived_topics[i], msg.tick, ns)
        if i in self._lost:
            self._lost.discard(i)
            self.get_logger().info(f'{conv.robot_name(i)} answers again (tick {w.tick})')
        if not self._got[i]:
            self._got[i] = True
            self._n_got += 1
        if self._waiting and self._mode == 'lockstep' and self._n_got == len(self._robots):
            self._advance()

    def _on_watchdog(self):
        build = self._build
        if build is not None and build.work.done() and not build.done.done():
            build.done.set_result(None)
        run = self._run
        if run is None:
            return
        if run.canceled:
            self._finish_run(False, f'canceled at tick {self._world.tick}')
        elif not run.started:
            if self._halted():
                return
            missing = self._unconnected()
            if missing and time.monotonic() < run.discovery_deadline:
                return
            if missing:
                self.get_logger().warning(
                    f'starting without a connected controller for {", ".join(missing)} '
                    f'(discovery_timeout {self._settings.discovery_timeout} s)')
            run.started = True
            self._begin_tick()
        elif self._waiting and self._mode == 'lockstep':
            self._check_deadline()
        elif self._holding:
            self._check_recorders()

    def _on_recorder_progress(self, msg):
        self._gate.report(msg.node, msg.session, msg.closing, msg.topics, msg.stamps)
        if self._holding:
            self._resume()

    def _resume(self):
        """Begin the held tick if the run may go on (it re-checks the recorders)."""
        run = self._run
        if run is not None and run.started and not run.canceled and not self._waiting \
                and not self._halted():
            self._begin_tick()

    def _check_recorders(self):
        """Check the recorders the held tick waits for.

        Forget those gone from the graph, warn after `timeout`, declare the lagging ones lost
        after `lost_after`.
        """
        s = self._settings
        now = time.monotonic()
        w = self._world
        if now - self._hold_checked >= RECORDER_CHECK:
            self._hold_checked = now
            alive = set()
            for info in self.get_publishers_info_by_topic(conv.RECORDER_PROGRESS):
                ns = info.node_namespace.rstrip('/')
                alive.add(f'{ns}/{info.node_name}')
            for gone in self._gate.forget_nodes(alive):
                self.get_logger().warning(f'recorder {gone.node} left the graph; no longer '
                                          'waiting for it')
        lags = self._gate.behind(w.tick, conv.tick_ns(w.tick, w.scenario.world.control_period))
        elapsed = now - self._hold_start
        if lags and elapsed >= s.lost_after:
            sessions = sorted({lag.session for lag in lags})
            self._gate.drop(sessions)
            nodes = sorted({lag.node for lag in lags})
            self.get_logger().warning(
                f'tick {w.tick}: recorder {", ".join(nodes)} {self._lag_text(lags[0])} for '
                f'{s.lost_after:g} s (lost_after): declared lost, no longer waited for')
        elif lags:
            if elapsed >= s.timeout:
                self._warn('recorder', f'tick {w.tick}: waiting for recorder {lags[0].node}, '
                           f'{self._lag_text(lags[0])} ({elapsed:.1f} s; declared lost after '
                           f'{s.lost_after:g} s)')
            return
        self._resume()

    def _lag_text(self, lag):
        period = self._world.scenario.world.control_period
        got = (f'at tick {round(lag.recorded / 1e9 / period)}' if lag.recorded >= 0
               else 'nothing yet')
        return f'{lag.topic} {got}, needs tick {round(lag.needed / 1e9 / period)}'

    def _check_deadline(self):
        """Lockstep: wait for every answer; declare robots lost only after `lost_after`.

        A robot that answered the earlier ticks is waited for up to `lost_after` s (with a
        warning after `timeout`); a robot already lost only `timeout` s, until it answers
        again. The tick advances when nobody is waited for any more.
        """
        s = self._settings
        elapsed = time.monotonic() - self._tick_start
        missing = [i for i, got in enumerate(self._got) if not got]
        pending = [i for i in missing if i not in self._lost]
        if pending and elapsed >= s.lost_after:
            self._lost.update(pending)
            self.get_logger().warning(
                f'tick {self._world.tick}: no command from '
                f'{", ".join(conv.robot_name(i) for i in pending)} for {s.lost_after:g} s '
                '(lost_after): declared lost')
        elif pending:
            if elapsed >= s.timeout:
                self._warn('waiting', f'tick {self._world.tick}: waiting for '
                           f'{", ".join(conv.robot_name(i) for i in pending)} '
                           f'({elapsed:.1f} s; declared lost after {s.lost_after:g} s)')
            return
        elif elapsed < s.timeout:
            return
        self._advance()

    def _on_stepper(self):
        if self._run is not None and self._waiting and self._mode == 'realtime':
            self._advance()

    def _advance(self):
        """Apply the commands (missing ones held or stopped), step once, publish, go on."""
        w = self._world
        if self._n_got < len(self._robots):
            missing = [i for i, got in enumerate(self._got) if not got]
            names = [conv.robot_name(i) for i in missing]
            self._missed += 1
            self._missing.update(names)
            if self._settings.on_missing == 'stop':
                self._cmd[missing] = 0.0
            action = 'held their last command' if self._settings.on_missing == 'hold' \
                else 'stopped'
            self._warn('missed', f'tick {w.tick}: no command from lost {", ".join(names)}; '
                       f'{action} ({self._missed} missed deadlines so far)')
        w.step(self._cmd)
        self._got = [False] * len(self._robots)
        self._n_got = 0
        self._waiting = False
        self._readings = w.readings()
        self._publish_state(viz=w.done or w.tick % self._settings.publish_every == 0)
        if w.done:
            self._result_pub.publish(self._trial_result())
        steps = self._steps
        if steps is not None and w.tick >= steps.target:
            self._steps = None
            steps.future.set_result((True, f'reached tick {w.tick}'
                                     + (' (end of the trial)' if w.done else '')))
        run = self._run
        if run is None:
            return
        if run.goal_handle is not None:
            now = time.monotonic()
            if now - run.last_feedback >= FEEDBACK_PERIOD or w.tick >= run.target:
                run.last_feedback = now
                run.goal_handle.publish_feedback(SimulateSteps.Feedback(
                    tick=w.tick, ticks_total=run.target, missed_deadlines=self._missed))
        if w.tick >= run.target:
            self._finish_run(True, f'reached tick {w.tick}' + (' (end of the trial)'
                                                               if w.done else ''))
        elif run.canceled:
            self._finish_run(False, f'canceled at tick {w.tick}')
        elif not self._halted():
            self._begin_tick()

    def _warn(self, key, text):
        """Log a warning, at most once per WARN_PERIOD for each kind of problem (key)."""
        now = time.monotonic()
        if now - self._warned.get(key, -math.inf) >= WARN_PERIOD:
            self._warned[key] = now
            self.get_logger().warning(text)

    def _finish_run(self, success, message):
        run, self._run = self._run, None
        steps, self._steps = self._steps, None
        self._waiting = False
        self._holding = False
        for future in (run.future if run else None, steps.future if steps else None):
            if future is not None and not future.done():
                future.set_result((success, message))

    # --- publishing ------------------------------------------------------------------

    def _stamp(self):
        w = self._world
        return conv.time_msg(conv.tick_ns(w.tick, w.scenario.world.control_period))

    def _publish_state(self, viz):
        w = self._world
        ns = conv.tick_ns(w.tick, w.scenario.world.control_period)
        stamp = conv.time_msg(ns)
        self._state_pub.publish(conv.world_state_msg(w, self._readings, stamp, self._kinds))
        self._gate.sent(self._state_pub.topic_name, w.tick, ns)
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=stamp))
            self._gate.sent(self._clock_pub.topic_name, w.tick, ns)
        if not viz:
            return
        frame = self._settings.frame_id
        m = w.n_shepherds
        # Built only for a subscriber, and at tick 0, kept in the history for late ones.
        first = w.tick == 0
        for pub, sl in zip(self._poses_pub, (slice(0, m), slice(m, None))):
            if first or pub.get_subscription_count():
                pub.publish(conv.pose_array_msg(w.pos[sl], w.theta[sl], frame, stamp))
                self._gate.sent(pub.topic_name, w.tick, ns)
        if first or self._markers_pub.get_subscription_count():
            self._markers_pub.publish(conv.markers_msg(w, frame, stamp))
            self._gate.sent(self._markers_pub.topic_name, w.tick, ns)

    def _trial_result(self):
        return conv.trial_result_msg(self._world.outcome(), self._stamp(),
                                     self._world.n_shepherds, self._missed, self._missing)

    # --- services and action -----------------------------------------------------------

    async def _on_reset(self, request, response):
        response.tick = self._world.tick
        if self._build is not None:
            response.success = False
            response.message = 'busy: reset_world is building a new trial'
            return response
        try:
            settings, base = ros_params.from_node(self)
            changes = conv.reset_changes(request)
            scenario = base.replace(**changes)
            ros_params.check_together(settings, scenario)
            world = await self._build_world(scenario, request.seed, settings.engine)
        except ConfigError as exc:
            response.success, response.message = False, str(exc)
            response.tick = self._world.tick
            return response
        if self._run is not None:
            self._finish_run(False, 'interrupted by reset_world')
        try:   # parameters set while the world was built apply too
            settings, _ = ros_params.from_node(self)
        except ConfigError:
            pass
        self._settings = settings
        self._install(world, settings)
        self._sync_parameters(changes, request.seed)
        response.success, response.tick = True, 0
        response.message = (f'new trial: seed {world.seed}, {world.n_shepherds} shepherds, '
                            f'{world.n_sheep} sheep, {world.ticks} ticks')
        return response

    async def _build_world(self, scenario, seed, engine):
        """Build a World on a worker thread while the executor goes on serving."""
        work = concurrent.futures.Future()

        def build():
            try:
                work.set_result(World(scenario, seed, engine))
            except BaseException as exc:   # MemoryError too: the caller refuses the reset
                work.set_exception(exc)
        self._build = _Build(work, Future())
        threading.Thread(target=build, name='reset_world', daemon=True).start()
        try:
            await self._build.done   # the watchdog resolves it
        finally:
            self._build = None
        return work.result()

    def _sync_parameters(self, changes, seed):
        """Keep the parameters equal to the trial that reset_world built."""
        from rclpy.parameter import Parameter
        params = [Parameter(k, value=v) for k, v in changes.items()]
        if seed < 2 ** 63:
            params.append(Parameter('seed', value=int(seed)))
        for result in self.set_parameters(params):
            if not result.successful:
                self.get_logger().warning(f'parameters not updated: {result.reason}')

    async def _on_step_world(self, request, response):
        response.success, response.message = True, 'nothing to do (steps = 0)'
        run = self._run
        if not request.steps:
            pass
        elif run is not None and self._halted() and self._build is None:
            # a paused run (autostart, pause, simulate_steps): advance it, then pause again
            self._steps = _Steps(min(run.target, self._world.tick + int(request.steps)), Future())
            future = self._steps.future
            self._resume()
            response.success, response.message = await future
        else:
            future, error = self._start_run(request.steps, ignore_pause=True)
            if future is None:
                response.success, response.message = False, error
            else:
                response.success, response.message = await future
        response.tick = self._world.tick
        return response

    def _on_pause(self, request, response):
        self._paused = bool(request.data)
        w = self._world
        error = ''
        if self._paused:
            response.message = f'paused at tick {w.tick}'
        elif self._run is None:
            future, error = self._start_run(0)
            response.message = error or f'running from tick {w.tick} to the end of the trial'
        else:
            self._resume()
            response.message = f'resumed at tick {w.tick}'
        response.success = not error
        return response

    def _on_goal(self, goal_request):
        """Accept every goal: one that cannot run is aborted with its reason (_execute)."""
        return GoalResponse.ACCEPT

    def _on_cancel(self, goal_handle):
        if self._run is not None and self._run.goal_handle is goal_handle:
            self._run.canceled = True  # the watchdog ends the run
        return CancelResponse.ACCEPT

    async def _execute(self, goal_handle):
        try:
            future, error = self._start_run(goal_handle.request.steps, goal_handle=goal_handle)
            if future is None:
                self.get_logger().warning(f'simulate_steps goal refused: {error}')
                success, message = False, error
            else:
                success, message = await future
        except Exception as exc:
            success, message = False, self._unexpected('simulate_steps', exc)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return SimulateSteps.Result(success=success, message=message, tick=self._world.tick,
                                    trial=self._trial_result())

    # --- parameters --------------------------------------------------------------------

    def _on_set_parameters(self, params):
        try:
            settings, _ = ros_params.from_node(self, params)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:
            return SetParametersResult(successful=False,
                                       reason=self._unexpected('set parameters', exc))
        old, self._settings = self._settings, settings
        if (settings.timeout, settings.real_time_factor) != (old.timeout, old.real_time_factor):
            self._set_timers()
        return SetParametersResult(successful=True)


def main(args=None):
    return run_nodes('sim_node', lambda: [SimNode()], args)


if __name__ == '__main__':
    sys.exit(main())
