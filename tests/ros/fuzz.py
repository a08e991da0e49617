"""Hypothesis fuzzing of a running sim graph: random requests, parameters and wheel commands.

`Target` is one graph (a sim_node and a controller process per shepherd, in the domain and
namespace it is given) and the client that drives it. `machine(target)` returns a Hypothesis
state machine whose rules send random ResetWorld, StepWorld, pause and SimulateSteps
requests, random parameter sets of every declared parameter of the sim node and of a
controller node (any type; NaN, +-inf, 1e300, negatives, empty, unicode and very long
strings), and random WheelCommands (NaN, inf, huge values, wrong ticks). After every input it
checks that every node is alive, that the sim and the controller answer a parameter get
within ANSWER_TIMEOUT, that the last world_state is finite and that every refusal is one
line. Requests that run the world are not waited for (a run may be long): their answers are
checked as they come. `Target.restore` puts every parameter back and starts a clean trial, so
that `reference_trial` can then compare a normal trial with the in-process World.
tests/ros/test_fuzz.py runs it briefly, benchmarks/bench_fuzz.py long.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

from hypothesis import strategies as st
from hypothesis.stateful import invariant, initialize, rule, RuleBasedStateMachine

ANSWER_TIMEOUT = 2.0     # s: a parameter get must be answered within this
REQUEST_WAIT = 0.05      # s: how long a request that runs the world is waited for at most
CONTROLLER = 'shepherd_0/controller_node'
CONTROLLER_DEFAULTS = {'controller': 'table1', 'controller_values': [], 'output': 'wheels',
                       'index': -1, 'seed': 0}
UINT64 = 2 ** 64 - 1
INT64 = 2 ** 63 - 1

# Values of every kind a parameter can hold, biased to the hostile ones.
special_floats = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -0.0,
                                  -1.0, 5e-324, 1e-300])
floats = st.one_of(special_floats, st.floats(allow_nan=True, allow_infinity=True),
                   st.floats(-10.0, 10.0))
ints = st.one_of(st.sampled_from([0, -1, 1, -7, INT64, -INT64 - 1, 2 ** 40]),
                 st.integers(-10, 100), st.integers(-INT64 - 1, INT64))
texts = st.one_of(st.sampled_from(['', ' ', 'not a topic!!', '/clock', 'é', '\u2603' * 3,
                                   'x' * 5000, '{node}/x', '..', '/', 'camera', 'realtime',
                                   'pymunk', 'stop', 'twist', 'strombom', 'sheep']),
                  st.text(max_size=40), st.text(min_size=300, max_size=2000))
values = st.one_of(floats, ints, st.booleans(), texts,
                   st.lists(floats, max_size=14), st.lists(ints, min_size=1, max_size=5),
                   st.lists(st.booleans(), min_size=1, max_size=3),
                   st.lists(st.text(max_size=8), min_size=1, max_size=3))
small_counts = st.one_of(st.integers(0, 6), st.integers(0, 2 ** 32 - 1))


@dataclass
class Target:
    """A running graph to fuzz: `graph` (bringup.Bringup), `client` (bringup.SimClient)."""

    graph: object
    client: object
    sim_params: dict          # the sim's parameters at start-up, restored between examples
    shepherds: int
    inputs: int = 0           # inputs sent so far
    pending: list = field(default_factory=list)   # (what, future) answers not yet checked
    publishers: list = field(default_factory=list)

    def __post_init__(self):
        from shepherd_msgs.msg import WheelCommand
        from shepherd_sim import conversions as conv
        self.publishers = [self.client.node.create_publisher(
            WheelCommand, conv.robot_topic(i, conv.WHEEL_CMD), conv.LOCKSTEP_QOS)
            for i in range(self.shepherds)]
        from shepherd_sim import ros_params
        self.sim_names = ros_params.names()
        self.sim_defaults = dict(ros_params.values_of(), **self.sim_params)
        self.nodes = {name: self._clients(name) for name in ('sim_node', CONTROLLER)}

    def _clients(self, node: str) -> dict:
        """Parameter service clients of `node`, made once (a new client must be discovered)."""
        from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
        from shepherd_evolution.bringup import topic
        name = topic(self.client.namespace, node)
        make = self.client.node.create_client
        return {'get': make(GetParameters, f'{name}/get_parameters'),
                'set': make(SetParameters, f'{name}/set_parameters'),
                'atomic': make(SetParametersAtomically, f'{name}/set_parameters_atomically')}

    def _parameters(self, node: str, kind: str, request, timeout: float):
        """Call a parameter service of `node`; its answer within `timeout` s, or an error."""
        return self.client._call(self.nodes[node][kind], request, timeout,
                                 f'{node} {kind} parameters')

    def set_values(self, node: str, values: dict, atomic: bool = False,
                   timeout: float = ANSWER_TIMEOUT) -> list:
        from rclpy.parameter import Parameter
        kind = 'atomic' if atomic else 'set'
        req = self.nodes[node][kind].srv_type.Request(parameters=[
            Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        res = self._parameters(node, kind, req, timeout)
        return [res.result] if atomic else list(res.results)

    def get_value(self, node: str, name: str, timeout: float = ANSWER_TIMEOUT) -> None:
        from rcl_interfaces.srv import GetParameters
        res = self._parameters(node, 'get', GetParameters.Request(names=[name]), timeout)
        assert len(res.values) == 1, res

    def restore(self) -> None:
        """Put every parameter back, resume, and start a clean trial (the start-up seed)."""
        c = self.client
        result, = self.set_values('sim_node', self.sim_defaults, atomic=True, timeout=30.0)
        assert result.successful, result.reason
        result, = self.set_values(CONTROLLER, CONTROLLER_DEFAULTS, atomic=True, timeout=30.0)
        assert result.successful, result.reason
        c.pause(False)
        reply = c.reset(self.sim_params.get('seed', 0), timeout=60.0)
        assert reply.success, reply.message
        self.check_pending(wait=True)

    def send(self, what: str, future) -> None:
        """Count an input; wait REQUEST_WAIT for its answer at most (checked when it comes)."""
        self.inputs += 1
        self.note(what)
        self.pending.append((what, future))
        self._spin(future, REQUEST_WAIT)

    def _spin(self, future, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not future.done() and time.monotonic() < end:
            self.client.executor.spin_once(timeout_sec=0.01)

    def check_pending(self, wait: bool = False) -> None:
        """Check the answers that arrived: every refusal is one line."""
        for what, future in list(self.pending):
            if wait:
                self._spin(future, 30.0)
            if not future.done():
                continue
            self.pending.remove((what, future))
            answer = future.result()
            if hasattr(answer, 'get_result_async'):          # a goal handle: its result next
                if answer.accepted:
                    self.pending.append((what + ' result', answer.get_result_async()))
                continue
            answer = getattr(answer, 'result', answer)       # action result wrapper
            message = getattr(answer, 'message', '')
            assert '\n' not in message, f'{what}: {message!r}'

    def note(self, text: str) -> None:
        """Remember an input (the last few are named when an invariant fails)."""
        self.recent = (getattr(self, 'recent', []) + [text[:300]])[-5:]

    def check(self) -> None:
        """The invariants: alive, answering within ANSWER_TIMEOUT, finite, one-line refusals."""
        try:
            self._check()
        except Exception as exc:   # noqa: B902 (any failure, with the inputs that led to it)
            raise AssertionError(f'{exc} after the inputs {getattr(self, "recent", [])}') \
                from exc

    def _check(self) -> None:
        c = self.client
        self.graph.check()
        self.get_value('sim_node', 'seed')
        self.get_value(CONTROLLER, 'seed')
        self.check_pending()
        state = c.last_state
        if state is not None:
            numbers = [*state.x, *state.y, *state.theta, state.goal_x, state.goal_y,
                       state.sim_time, state.goal_radius, state.goal_region_radius]
            assert all(math.isfinite(v) for v in numbers), f'non-finite world_state {state.tick}'

    def set_parameter(self, node: str, name: str, value) -> None:
        self.inputs += 1
        self.note(f'{node} {name}={value!r}')
        try:
            results = self.set_values(node, {name: value})
        except (OverflowError, TypeError, ValueError):
            return   # rclpy cannot send this value at all (not an input the node sees)
        for r in results:
            assert '\n' not in r.reason, f'{node} {name}={value!r}: {r.reason!r}'


def machine(target: Target):
    """Return the RuleBasedStateMachine class that fuzzes `target`."""
    from rclpy.action import ActionClient
    from shepherd_msgs.action import SimulateSteps
    from shepherd_msgs.msg import WheelCommand
    from shepherd_msgs.srv import ResetWorld, StepWorld
    from shepherd_controller.controller_node import NAMES as CONTROLLER_NAMES
    from std_srvs.srv import SetBool
    c = target.client
    action = ActionClient(c.node, SimulateSteps, 'simulate_steps')
    step_client = c.node.create_client(StepWorld, 'step_world')
    pause_client = c.node.create_client(SetBool, 'pause')

    class SimFuzz(RuleBasedStateMachine):

        @initialize()
        def clean(self):
            target.restore()

        @rule(seed=st.one_of(st.integers(0, 10), st.integers(0, UINT64)),
              n_shepherds=small_counts, n_sheep=small_counts,
              sensor_states=st.one_of(st.sampled_from([0, 4, 6]), st.integers(0, 255)),
              set_noise=st.booleans(), noise_p=st.one_of(st.floats(0, 1), floats),
              noise_on=st.one_of(st.sampled_from(['', 'all', 'sheep', 'goal']), texts),
              set_goal=st.booleans(), goal_x=floats, goal_y=floats)
        def reset_world(self, seed, **fields):
            req = ResetWorld.Request(seed=seed, **fields)
            target.send(f'reset_world {req}', c._reset.call_async(req))

        @rule(steps=st.one_of(st.integers(0, 20), st.integers(0, UINT64)))
        def step_world(self, steps):
            req = StepWorld.Request(steps=steps)
            target.send(f'step_world {steps}', step_client.call_async(req))

        @rule(paused=st.booleans())
        def pause(self, paused):
            target.send(f'pause {paused}', pause_client.call_async(SetBool.Request(data=paused)))

        @rule(steps=st.one_of(st.integers(0, 20), st.integers(0, UINT64)))
        def simulate_steps(self, steps):
            goal = SimulateSteps.Goal(steps=steps)
            target.send(f'simulate_steps {steps}', action.send_goal_async(goal))

        @rule(name=st.sampled_from(target.sim_names), value=values)
        def set_sim_parameter(self, name, value):
            target.set_parameter('sim_node', name, value)

        @rule(name=st.sampled_from(CONTROLLER_NAMES), value=values)
        def set_controller_parameter(self, name, value):
            target.set_parameter(CONTROLLER, name, value)

        @rule(robot=st.integers(0, target.shepherds - 1),
              tick=st.one_of(st.integers(0, 40), st.integers(0, UINT64)),
              left=floats, right=floats)
        def wheel_command(self, robot, tick, left, right):
            target.inputs += 1
            target.note(f'wheel_cmd {robot} tick {tick} ({left!r}, {right!r})')
            target.publishers[robot].publish(WheelCommand(tick=tick, left=left, right=right))

        @invariant()
        def alive_answering_finite(self):
            target.check()

    return SimFuzz


def reference_trial(target: Target, ref, scenario, seed: int) -> None:
    """Restore the graph, run a normal trial and compare its F with the in-process World."""
    target.restore()
    result = target.client.simulate(0, timeout=120.0)
    _, outcome, _ = ref(scenario, seed)
    assert result.success, result.message
    assert result.trial.fitness == outcome.fitness
    assert result.trial.missed_deadlines == 0
