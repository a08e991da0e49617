"""Fixtures of the ROS node tests: real node processes started as `shepherd run` does.

Every graph gets its own namespace, so tests never see each other's nodes; `ros_env`
(tests/conftest.py) restricts discovery to this machine and gives this test process its own
ROS domain id, which the node processes inherit.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
import itertools
import os

import numpy as np
import pytest

from shepherd_evolution import bringup
from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.world import World
from tests.ros import ros2cli

_names = itertools.count()


def unique_namespace(tag: str) -> str:
    return f'/t{os.getpid()}_{tag}_{next(_names)}'


@pytest.fixture(scope='module')
def ros2():
    """The real `ros2` command line: a full install's or the ros2cli-kit's (ros2cli.py)."""
    found, why = ros2cli.find()
    if found is None:
        pytest.skip(why)
    return found


@dataclass
class Graph:
    """Node processes of one sim (and its controllers), and the client driving it."""

    graph: bringup.Bringup
    client: bringup.SimClient
    namespace: str
    scenario: ScenarioConfig
    seed: int


def reference(scenario: ScenarioConfig, seed: int, controller=paper.TABLE1, engine='fast'):
    """Run the in-process trial: (world at the end, outcome, {tick: (pos, theta)})."""
    world = World(scenario, seed, engine)
    table = as_table(controller, scenario.sensor_states)
    states = {0: (world.pos.copy(), world.theta.copy())}
    while not world.done:
        world.step(table[world.readings()])
        states[world.tick] = (world.pos.copy(), world.theta.copy())
    return world, world.outcome(), states


@pytest.fixture
def make_graph(ros_env, tmp_path):
    """Start node graphs; everything stops at teardown.

    The factory takes shepherds, sheep, duration, seed, processes ('container' or
    'separate'), sim_params, controller_params (default: controller table1), sensing_params
    (camera sensing: line_of_sight_node parameters), controllers, sim, tag, namespace,
    domain_id, keep (world_state ticks to store) and wait (until the graph is connected), and
    returns a Graph.
    """
    started = []

    def make(shepherds=3, sheep=5, duration=20.0, seed=1, processes='container',
             sim_params=None, controller_params=None, controllers=True, tag='g', env=None,
             keep=None, namespace=None, domain_id=None, wait=True, sim=True,
             sensing_params=None):
        ns = namespace or unique_namespace(tag)
        scn = ScenarioConfig(n_shepherds=shepherds, n_sheep=sheep, duration=duration)
        child_env = dict(ros_env.env if env is None else env)
        if domain_id is not None:
            child_env['ROS_DOMAIN_ID'] = str(domain_id)
        logs = tmp_path / ns.strip('/')
        graph = bringup.Bringup(child_env, log_dir=logs, grace=5.0)
        started.append(graph)
        params = dict(n_shepherds=shepherds, n_sheep=sheep, duration=float(duration),
                      seed=seed, **(sim_params or {}))
        if sim:
            graph.start('sim_node', bringup.sim_command(ns, params))
        if controllers:
            for name, argv in bringup.controller_commands(
                    processes, shepherds, ns, controller_params or {'controller': 'table1'},
                    sensing_params):
                graph.start(name, argv)
        client = bringup.SimClient(ns, domain_id=domain_id, keep=keep, check=graph.check,
                                   name='test_client')
        started.append(client)
        if wait:
            if controllers:
                client.wait_ready(shepherds, timeout=90.0, camera=sensing_params is not None)
            else:
                client.spin_until(lambda: client.missing(0) == [], 90.0, 'the sim node')
        return Graph(graph, client, ns, scn, seed)

    yield make
    for thing in reversed(started):
        if isinstance(thing, bringup.SimClient):
            thing.close()
        else:
            thing.shutdown()


@pytest.fixture
def other_domain_id(ros_env):
    """Hold a second ROS domain id (file lock) for the test, as tests/conftest.py does."""
    with bringup.claim_domain_ids(1, exclude=(ros_env.domain_id,)) as ids:
        yield ids[0]


@pytest.fixture
def domain_ids(ros_env):
    """claim(n): hold n more ROS domain ids for the test (file locks, as tests/conftest.py)."""
    with contextlib.ExitStack() as stack:
        def claim(n):
            return stack.enter_context(bringup.claim_domain_ids(n, exclude=(ros_env.domain_id,)))
        yield claim


def assert_state_equal(msg, pos, theta):
    """Assert that a WorldState message holds exactly (bit for bit) these poses."""
    from shepherd_sim.conversions import world_state_arrays
    got_pos, got_theta, _ = world_state_arrays(msg)
    np.testing.assert_array_equal(got_pos, pos)
    np.testing.assert_array_equal(got_theta, theta)


@pytest.fixture
def ref():
    """Give the tests the helpers of this conftest (which they cannot import).

    ref.trial(scn, seed, controller) is `reference`; ref.state_equal(msg, pos, theta) is
    `assert_state_equal`.
    """
    from types import SimpleNamespace
    return SimpleNamespace(trial=reference, state_equal=assert_state_equal)
