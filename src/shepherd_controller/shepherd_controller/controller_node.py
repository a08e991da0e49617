"""A shepherd's controller as a ROS 2 node (one identical node per robot).

In namespace `shepherd_<i>` it answers each `line_of_sight` reading I of tick k with a
`WheelCommand` for tick k on `wheel_cmd` (for the simulator), and/or a `geometry_msgs/Twist`
on `cmd_vel`, which is what the e-puck's ROS 2 driver (epuck_ros2) takes, so the same node
drives a real robot. What it answers depends on the controller's kind
(`shepherd_controller.kinds`):

* a table (Eq. 2, `table1`, ...): the wheel speeds (v_l,I, v_r,I) of row I;
* a computing kind that observes the world state (`strombom`, `strombom_arc`): its wheels for
  the `world_state` message of tick k (WorldState: every robot's pose and the goal, standing
  in for an overhead tracking camera). Remap `world_state` to the sim's (or the tracker's)
  topic, e.g. `-r world_state:=/world_state`; the reading of tick k is only the cue that the
  sim waits for tick k, so both kinds keep the same lockstep contract.

Parameters (changeable at run time; a bad value is rejected and the old controller kept):
`controller` (preset name or controller YAML file), `controller_values` (8 or 12 numbers in
[-1, 1]; non-empty overrides `controller`), `output` (wheels | twist | both),
`cmd_vel_stamped` (geometry_msgs/TwistStamped instead of Twist; read at start-up only), and for a
computing kind `index` (its robot in world_state; -1: i of the namespace `shepherd_<i>`) and
`seed` (the trial's seed: the dog's simulated tracking noise, sigma > 0, draws from that
trial's noise key, as in-process).
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from shepherd_msgs.msg import LineOfSight, WheelCommand, WorldState
from shepherd_sim import conversions as wire
from shepherd_sim.errors import ConfigError
from shepherd_sim.node_main import run_nodes
from shepherd_sim.spawn import noise_key

from . import conversions as conv
from .kinds import controller_kind, Observation, WORLD_STATE

PARAMETERS = (
    ('controller', 'table1', 'preset name (table1, ...) or path of a controller YAML file'),
    ('controller_values', [], 'normalised wheel speeds vl0 vr0 vl1 vr1 ... (8 or 12 values in '
     '[-1, 1]); non-empty overrides controller'),
    ('output', 'wheels', 'wheels: WheelCommand on wheel_cmd (simulator); twist: '
     'geometry_msgs/Twist on cmd_vel (e-puck driver); both'),
    ('cmd_vel_stamped', False, 'cmd_vel carries geometry_msgs/TwistStamped instead of Twist '
     "(ros2_control's diff_drive_controller since Jazzy, e.g. webots_ros2_epuck); read at "
     'start-up only'),
    ('index', -1, 'computing kinds: index of this robot in world_state (-1: i of the namespace '
     'shepherd_<i>)'),
    ('seed', 0, "computing kinds: the trial's seed, whose noise key draws the simulated "
     'tracking noise (sigma > 0)'),
)
NAMES = [name for name, _, _ in PARAMETERS]
WORLD_STATE_TOPIC = 'world_state'
# The newest world state is all a dog needs; transient local, so the state of tick 0, published
# at reset_world before this subscription matched, still arrives.
WORLD_STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ControllerNode(Node):
    """Reading (and, for a computing kind, world state) in, wheel command out."""

    def __init__(self, namespace=None, context=None, cli_args=None):
        super().__init__('controller_node', namespace=namespace, context=context,
                         cli_args=cli_args)
        for name, default, text in PARAMETERS:
            self.declare_parameter(name, default, ParameterDescriptor(
                name=name, description=text, dynamic_typing=True))
        self._state_sub = None
        self._state = None           # newest WorldState
        self._cue = None             # LineOfSight of the tick the sim waits for, not answered
        (self._params, self._kind, self._index, self._key), output = self._configured()
        self._stamped = self.get_parameter('cmd_vel_stamped').value
        if not isinstance(self._stamped, bool):
            raise ConfigError(f'cmd_vel_stamped={self._stamped!r} must be true or false')
        self._wheel_pub = self._twist_pub = None
        self._set_output(output)
        self._set_observation()
        self.create_subscription(LineOfSight, wire.LINE_OF_SIGHT, self._on_reading,
                                 wire.LOCKSTEP_QOS)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _configured(self, changes=()):
        values = {p.name: p.value for p in self.get_parameters(NAMES)}
        values.update({p.name: p.value for p in changes if p.name in values})
        params = conv.controller_from_parameters(values['controller'],
                                                 values['controller_values'])
        kind = controller_kind(params)
        index, seed = conv.check_index(values['index']), conv.check_seed(values['seed'])
        key = None
        if kind.observes == WORLD_STATE:   # only a computing kind needs its robot and seed
            index = conv.robot_index(index, self.get_namespace())
            key = noise_key(seed)
        return (params, kind, index, key), conv.check_output(values['output'])

    def _set_observation(self):
        """Subscribe to world_state while the controller is a computing kind."""
        wanted = self._kind.observes == WORLD_STATE
        if wanted and self._state_sub is None:
            self._state_sub = self.create_subscription(WorldState, WORLD_STATE_TOPIC,
                                                       self._on_state, WORLD_STATE_QOS)
        elif not wanted and self._state_sub is not None:
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
            self._state = None

    def _set_output(self, output):
        wheels, twist = output in ('wheels', 'both'), output in ('twist', 'both')
        if wheels and self._wheel_pub is None:
            self._wheel_pub = self.create_publisher(WheelCommand, wire.WHEEL_CMD,
                                                    wire.LOCKSTEP_QOS)
        if twist and self._twist_pub is None:
            self._twist_pub, self._send_twist = conv.cmd_vel_publisher(self, self._stamped)
        if not wheels and self._wheel_pub is not None:
            self.destroy_publisher(self._wheel_pub)
            self._wheel_pub = None
        if not twist and self._twist_pub is not None:
            self.destroy_publisher(self._twist_pub)
            self._twist_pub = None

    def _on_reading(self, msg):
        if self._kind.observes == WORLD_STATE:
            self._cue = msg
            self._answer_from_state()
            return
        try:
            left, right = self._kind.wheels(Observation(index=0, tick=msg.tick,
                                                        reading=msg.reading))
        except Exception as exc:   # a reading the controller cannot answer: never the end
            self.get_logger().warning(f'tick {msg.tick}: {exc}; no command sent',
                                      throttle_duration_sec=1.0)
            return
        self._publish(msg, left, right)

    def _on_state(self, msg):
        self._state = msg
        self._answer_from_state()

    def _answer_from_state(self):
        """Answer the waiting tick once the world state of that tick is in (either comes first)."""
        cue, state = self._cue, self._state
        if cue is None or state is None or state.tick != cue.tick:
            return
        self._cue = None
        try:
            left, right = self._kind.wheels(conv.observation(state, self._index, self._key))
        except Exception as exc:   # e.g. a malformed world state: no command, never the end
            self.get_logger().warning(f'tick {cue.tick}: {exc}; no command sent',
                                      throttle_duration_sec=1.0)
            return
        self._publish(cue, left, right)

    def _publish(self, msg, left, right):
        if self._wheel_pub is not None:
            self._wheel_pub.publish(conv.wheel_command_msg(msg, left, right))
        if self._twist_pub is not None:
            self._send_twist(conv.twist_msg(left, right))

    def _on_set_parameters(self, params):
        if any(p.name == 'cmd_vel_stamped' and p.value != self._stamped for p in params):
            return SetParametersResult(successful=False,
                                       reason='cmd_vel_stamped is read at start-up only')
        try:
            (new, kind, index, key), output = self._configured(params)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:   # unexpected: refused, logged once, the node goes on
            reason = f'unexpected {type(exc).__name__}: {" ".join(str(exc).split())}'
            self.get_logger().error(f'set parameters failed: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        if new != self._params:
            self.get_logger().info(f'controller {kind.name}: '
                                   f'{list(getattr(new, "values", None) or new.params)}')
        self._params, self._kind, self._index, self._key = new, kind, index, key
        self._set_output(output)
        self._set_observation()
        return SetParametersResult(successful=True)


def main(args=None):
    return run_nodes('controller_node', lambda: [ControllerNode()], args)


if __name__ == '__main__':
    sys.exit(main())
