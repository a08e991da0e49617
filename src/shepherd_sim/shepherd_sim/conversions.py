"""Message <-> core conversions of the simulator, and the wire conventions of the graph.

The sim node (`sim_node.py`) only wires topics to these functions; the core never sees a
message. The wire conventions (topic names, QoS) are shared with the controller nodes:

- per shepherd i, relative to the sim's namespace: `shepherd_<i>/line_of_sight`
  (LineOfSight, sim -> controller) and `shepherd_<i>/wheel_cmd` (WheelCommand, controller ->
  sim). Both use `LOCKSTEP_QOS`: reliable, depth 10, transient local, so that a controller that
  (re)starts gets the current reading at once, and a command published just before the sim
  matched the controller still arrives. A publisher or subscriber on these topics must offer
  transient-local durability too, or it will not match.
"""
from __future__ import annotations

import array
import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray
import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from shepherd_msgs.msg import LineOfSight, TrialResult, WorldState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .errors import ConfigError

ROBOT_PREFIX = 'shepherd_'
LINE_OF_SIGHT = 'line_of_sight'
CAMERA_IMAGE = 'camera/image_raw'   # sensing: camera, instead of line_of_sight
WHEEL_CMD = 'wheel_cmd'

# Per-robot sensor readings and wheel commands (see the module docstring). Depth 1000: in
# realtime mode a recorder may lag that many ticks behind without losing a message (in
# lockstep the sim waits for it: recorder_lead).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
# world_state and /clock: every tick, and not held back by the lockstep loop, so the sim may
# run far ahead of a slow subscriber. A reliable sample dropped on a busy machine is resent
# only at the writer's next heartbeat (Fast DDS: every 3 s), and a subscriber lagging behind
# waits for it: the history must cover seconds of ticks or the sample is gone (a recording
# once lost 20 /clock ticks in a row, 5.7 s behind). Transient local, so that a recorder whose
# subscription the sim matches late still gets the ticks before it (the history).
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A subscriber that wants only what is published from now on (the trial client).
STATE_LIVE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
# trial_result: latched, a late subscriber still gets the last trial's outcome.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Visualisation (poses, markers), every publish_every ticks: 1000 messages are many seconds.
# Volatile subscribers (RViz; for /clock, the best-effort depth-1 profile of ROS 2 nodes) match
# these profiles and get no history.
VIZ_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The simulated cameras' images (sensing: camera), reliable and volatile: a late subscriber
# gets the next image, never a stale one, and the history holds only the images a lockstep
# recorder may still have to take (the sim runs at most recorder_lead ticks ahead of it; the
# line_of_sight_node answers every image before the next one goes out). Real cameras publish
# with the sensor-data profile (best effort, depth 5); line_of_sight_node reads either.
CAMERA_SLACK = 2


def camera_qos(recorder_lead: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=recorder_lead + CAMERA_SLACK,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


# Recorders report their progress here (shepherd_msgs/RecorderProgress), lockstep sims listen.
RECORDER_PROGRESS = '/recorder_progress'
RECORDER_PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.VOLATILE)

GREEN = (0.1, 0.7, 0.2)
RED = (0.85, 0.15, 0.1)
BLUE = (0.1, 0.3, 0.9)


def robot_name(i: int) -> str:
    """Return the name (and namespace, relative to the sim) of shepherd i: `shepherd_<i>`."""
    return f'{ROBOT_PREFIX}{i}'


def robot_topic(i: int, topic: str) -> str:
    """Return the relative name of a per-robot topic, e.g. `shepherd_3/wheel_cmd`."""
    return f'{robot_name(i)}/{topic}'


# --- time -------------------------------------------------------------------------

def tick_ns(tick: int, control_period: float) -> int:
    """Return the simulated time of a tick in integer ns (no float drift in long trials)."""
    return int(tick) * int(round(control_period * 1e9))


def time_msg(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def clock_msg(ns: int) -> Clock:
    return Clock(clock=time_msg(ns))


# --- sensor readings and commands ---------------------------------------------------

def line_of_sight_msg(tick: int, reading: int, stamp: Time) -> LineOfSight:
    msg = LineOfSight()
    msg.stamp = stamp
    msg.tick = int(tick)
    msg.reading = int(reading)
    return msg


def image_msg(pixels: np.ndarray, encoding: str, stamp: Time, frame_id: str):
    """Build a sensor_msgs/Image from (height, width, channels) uint8 pixels."""
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(pixels.shape[0]), int(pixels.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(pixels.shape[1] * pixels.shape[2])
    msg.data = _bytes(pixels)
    return msg


def check_command(left: float, right: float) -> tuple[float, float, str]:
    """Return the wheel command (left, right) as the sim applies it, and its problem.

    Non-finite values drop the command (returned as NaNs); finite values outside [-1, 1]
    are clipped. The problem is '' for a valid command.
    """
    if not (math.isfinite(left) and math.isfinite(right)):
        return math.nan, math.nan, f'non-finite wheel command ({left!r}, {right!r}) dropped'
    if -1.0 <= left <= 1.0 and -1.0 <= right <= 1.0:
        return left, right, ''
    clipped = min(1.0, max(-1.0, left)), min(1.0, max(-1.0, right))
    return clipped[0], clipped[1], (f'wheel command ({left!r}, {right!r}) outside [-1, 1] '
                                    f'clipped to ({clipped[0]}, {clipped[1]})')


# --- world state ---------------------------------------------------------------------

def _doubles(values) -> array.array:
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


def _bytes(values) -> array.array:
    return array.array('B', np.ascontiguousarray(values, dtype=np.uint8).tobytes())


def agent_kinds(n_shepherds: int, n_sheep: int) -> array.array:
    """Return WorldState.kind: shepherds first, then sheep."""
    return array.array('B', bytes([WorldState.KIND_SHEPHERD]) * n_shepherds
                       + bytes([WorldState.KIND_SHEEP]) * n_sheep)


def world_state_msg(world, readings, stamp: Time, kinds: array.array | None = None) -> WorldState:
    """Build the WorldState of a `shepherd_sim.world.World` and its current readings I."""
    scn = world.scenario
    msg = WorldState()
    msg.stamp = stamp
    msg.tick = int(world.tick)
    msg.sim_time = float(world.sim_time)
    msg.x = _doubles(world.pos[:, 0])
    msg.y = _doubles(world.pos[:, 1])
    msg.theta = _doubles(world.theta)
    msg.kind = kinds if kinds is not None else agent_kinds(world.n_shepherds, world.n_sheep)
    msg.reading = _bytes(readings)
    msg.goal_x, msg.goal_y = (float(v) for v in world.goal)
    msg.goal_radius = float(scn.goal_radius)
    msg.goal_region_radius = float(scn.goal_region_radius)
    return msg


def world_state_arrays(msg: WorldState) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """Return (pos (N, 2), theta (N,), goal (x, y)) of a WorldState, bit for bit."""
    pos = np.stack([np.frombuffer(msg.x, dtype=np.float64),
                    np.frombuffer(msg.y, dtype=np.float64)], axis=1)
    return pos, np.array(np.frombuffer(msg.theta, dtype=np.float64)), (msg.goal_x, msg.goal_y)


def trial_result_msg(outcome, stamp: Time, n_shepherds: int, missed_deadlines: int,
                     missing_robots) -> TrialResult:
    """Build the TrialResult of a `shepherd_sim.world.TrialOutcome` and the missed ticks."""
    msg = TrialResult()
    msg.stamp = stamp
    msg.seed = int(outcome.seed)
    msg.n_shepherds = int(n_shepherds)
    msg.n_sheep = int(outcome.n_sheep)
    msg.ticks = int(outcome.ticks)
    msg.sim_time = float(outcome.sim_time)
    msg.fitness = float(outcome.fitness)
    msg.success_rate = float(outcome.success)
    msg.sheep_in_goal = int(outcome.in_goal)
    msg.missed_deadlines = int(missed_deadlines)
    msg.missing_robots = sorted(missing_robots, key=_robot_order)
    return msg


def _robot_order(name: str):
    tail = name[len(ROBOT_PREFIX):]
    if name.startswith(ROBOT_PREFIX) and tail.isdigit():
        return (0, int(tail), name)
    return (1, 0, name)


# --- reset requests ------------------------------------------------------------------

def reset_changes(request) -> dict:
    """Return the ScenarioConfig changes of a ResetWorld request (fields at their default keep).

    A value given without its flag (noise_p without set_noise, a goal without set_goal) is a
    ConfigError rather than silently ignored.
    """
    changes = {}
    if request.n_shepherds:
        changes['n_shepherds'] = int(request.n_shepherds)
    if request.n_sheep:
        changes['n_sheep'] = int(request.n_sheep)
    if request.sensor_states:
        changes['sensor_states'] = int(request.sensor_states)
    if request.set_noise:
        changes['sensor_noise'] = float(request.noise_p)
    elif request.noise_p != 0.0:   # NaN too
        raise ConfigError(f'noise_p={request.noise_p!r} needs set_noise: true (without it the '
                          'noise is kept and noise_p must be 0)')
    if request.noise_on:
        changes['sensor_noise_on'] = request.noise_on
    if request.set_goal:
        changes['goal_x'] = float(request.goal_x)
        changes['goal_y'] = float(request.goal_y)
    elif request.goal_x != 0.0 or request.goal_y != 0.0:
        raise ConfigError(f'goal ({request.goal_x!r}, {request.goal_y!r}) needs set_goal: true '
                          '(without it the goal is kept and goal_x, goal_y must be 0)')
    return changes


# --- visualisation -------------------------------------------------------------------

def _pose(x: float, y: float, theta: float) -> Pose:
    p = Pose()
    p.position.x = float(x)
    p.position.y = float(y)
    p.orientation.z = math.sin(0.5 * theta)
    p.orientation.w = math.cos(0.5 * theta)
    return p


def pose_array_msg(pos, theta, frame_id: str, stamp: Time) -> PoseArray:
    """Build the PoseArray (planar poses, yaw as a quaternion) of some agents."""
    msg = PoseArray()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    rows = zip(np.asarray(pos).tolist(), np.asarray(theta).tolist())
    msg.poses = [_pose(x, y, t) for (x, y), t in rows]
    return msg


def _marker(ns: str, kind: int, frame_id: str, stamp: Time, rgb, alpha: float = 1.0) -> Marker:
    m = Marker()
    m.header.frame_id = frame_id
    m.header.stamp = stamp
    m.ns = ns
    m.id = 0
    m.type = kind
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)
    return m


def markers_msg(world, frame_id: str, stamp: Time) -> MarkerArray:
    """Build markers: shepherds (green), sheep (red), headings, goal, dashed goal region."""
    scn = world.scenario
    r = scn.world.robot_radius
    m = world.n_shepherds
    xy = np.asarray(world.pos).tolist()
    th = np.asarray(world.theta).tolist()
    gx, gy = (float(v) for v in world.goal)
    out = []
    for ns, rgb, rows in (('shepherds', GREEN, xy[:m]), ('sheep', RED, xy[m:])):
        mk = _marker(ns, Marker.SPHERE_LIST, frame_id, stamp, rgb)
        mk.scale.x = mk.scale.y = mk.scale.z = 2 * r
        mk.points = [Point(x=x, y=y, z=r) for x, y in rows]
        out.append(mk)
    heads = _marker('headings', Marker.LINE_LIST, frame_id, stamp, (0.0, 0.0, 0.0))
    heads.scale.x = 0.25 * r
    for (x, y), t in zip(xy, th):
        heads.points += [Point(x=x, y=y, z=2 * r),
                         Point(x=x + 1.5 * r * math.cos(t), y=y + 1.5 * r * math.sin(t), z=2 * r)]
    out.append(heads)
    goal = _marker('goal', Marker.CYLINDER, frame_id, stamp, BLUE)
    goal.pose.position.x, goal.pose.position.y = gx, gy
    goal.pose.position.z = 0.5 * r
    goal.scale.x = goal.scale.y = 2 * scn.goal_radius
    goal.scale.z = r
    out.append(goal)
    region = _marker('goal_region', Marker.LINE_LIST, frame_id, stamp, BLUE, 0.8)
    region.scale.x = 0.01
    R, k = scn.goal_region_radius, 72  # 72 segments, every other one drawn: a dashed circle
    for j in range(0, k, 2):
        a0, a1 = 2 * math.pi * j / k, 2 * math.pi * (j + 1) / k
        region.points += [Point(x=gx + R * math.cos(a0), y=gy + R * math.sin(a0)),
                          Point(x=gx + R * math.cos(a1), y=gy + R * math.sin(a1))]
    out.append(region)
    return MarkerArray(markers=out)
