"""Message <-> policy conversions of the controller nodes.

The wire conventions (topic names, QoS) are the simulator's: `shepherd_sim.conversions`.
"""
from __future__ import annotations

from geometry_msgs.msg import Twist
from shepherd_msgs.msg import WheelCommand, WorldState
from shepherd_sim import paper
from shepherd_sim.config import show
from shepherd_sim.errors import ConfigError

from .kinds import Observation
from .policy import ControllerParams
from .presets import load_controller

CMD_VEL = 'cmd_vel'
OUTPUTS = ('wheels', 'twist', 'both')
TWIST_QOS = 10  # reliable, volatile, depth 10: matches epuck_ros2 (depth 1) and ros2_control
BASE_FRAME = 'base_link'   # frame of a TwistStamped (REP 105)


def controller_from_parameters(controller: str, values) -> ControllerParams:
    """Return the controller named by the `controller` / `controller_values` parameters.

    Non-empty `controller_values` (8 or 12 numbers in [-1, 1], Eq. 2 order) win over
    `controller` (a preset name such as `table1`, or the path of a controller YAML file).
    """
    if isinstance(values, (str, bytes, bool, int, float)):
        raise ConfigError(f'controller_values={show(values)} must be a list of numbers')
    values = [] if values is None else list(values)
    if values:
        if any(isinstance(v, (bool, str, bytes)) for v in values):
            raise ConfigError(f'controller_values={show(values)} must be numbers')
        return ControllerParams(tuple(float(v) for v in values), name='controller_values')
    if not isinstance(controller, str) or not controller:
        raise ConfigError('controller must be a preset name or a controller YAML file, '
                          'or controller_values must hold 8 or 12 numbers')
    return load_controller(controller)


def check_index(index) -> int:
    """Check the `index` parameter: an integer >= 0, or -1 (from the namespace)."""
    if isinstance(index, bool) or not isinstance(index, int) or index < -1:
        raise ConfigError(f'index={show(index)} must be an integer >= 0, or -1 (from the '
                          'namespace)')
    return index


def robot_index(index, namespace: str) -> int:
    """Return this robot's index in world_state: `index` if >= 0, else i of shepherd_<i>."""
    from shepherd_sim.conversions import ROBOT_PREFIX
    if check_index(index) >= 0:
        return index
    last = namespace.rstrip('/').rsplit('/', 1)[-1]
    number = last[len(ROBOT_PREFIX):]
    if not last.startswith(ROBOT_PREFIX) or not number.isdigit():
        raise ConfigError(f'index=-1 takes the robot from the namespace {ROBOT_PREFIX}<i>, but '
                          f'the namespace is {namespace!r}; set index')
    return int(number)


def check_seed(seed) -> int:
    """Check the `seed` parameter: an integer >= 0 (a trial's seed)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f'seed={show(seed)} must be an integer >= 0')
    return seed


def observation(msg: WorldState, index: int, key: int) -> Observation:
    """Return what a computing kind observes of a WorldState, bit for bit: poses, goal, index."""
    from shepherd_sim.conversions import world_state_arrays
    pos, theta, goal = world_state_arrays(msg)
    m = sum(1 for k in bytes(msg.kind) if k == WorldState.KIND_SHEPHERD)
    if index >= m:
        raise ConfigError(f'index {index}: the world state has {m} shepherds')
    return Observation(index=index, tick=int(msg.tick), positions=pos, headings=theta,
                       n_shepherds=m, goal=goal, noise_key=key)


def check_output(output) -> str:
    if not isinstance(output, str) or output not in OUTPUTS:
        raise ConfigError(f'output={show(output)} is not allowed; choose one of: '
                          f'{", ".join(OUTPUTS)}')
    return output


def wheel_command_msg(reading_msg, left: float, right: float) -> WheelCommand:
    """Build the answer to a LineOfSight reading: same tick and stamp (the tick's sim time)."""
    msg = WheelCommand()
    msg.stamp = reading_msg.stamp
    msg.tick = reading_msg.tick
    msg.left = left
    msg.right = right
    return msg


def twist_msg(left: float, right: float, v_max: float = paper.V_MAX_SHEPHERD,
              axle: float = paper.AXLE) -> Twist:
    """Convert normalised wheel speeds to a body velocity (differential drive, e-puck).

    linear.x = (v_l + v_r) / 2 * v_max (m/s), angular.z = (v_r - v_l) * v_max / axle (rad/s).
    """
    msg = Twist()
    msg.linear.x = 0.5 * (left + right) * v_max
    msg.angular.z = (right - left) * v_max / axle
    return msg


def cmd_vel_publisher(node, stamped: bool):
    """Return (publisher, send) of body velocities on cmd_vel; send(Twist) publishes one.

    stamped: geometry_msgs/TwistStamped (stamp: the node's clock, frame base_link), what
    ros2_control's diff_drive_controller takes since Jazzy (webots_ros2_epuck); else Twist.
    """
    if not stamped:
        pub = node.create_publisher(Twist, CMD_VEL, TWIST_QOS)
        return pub, pub.publish
    from geometry_msgs.msg import TwistStamped
    pub = node.create_publisher(TwistStamped, CMD_VEL, TWIST_QOS)

    def send(twist):
        msg = TwistStamped(twist=twist)
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = BASE_FRAME
        pub.publish(msg)
    return pub, send
