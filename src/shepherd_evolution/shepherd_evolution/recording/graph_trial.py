"""One trial through the real node graph, recorded to MCAP.

This is what evolution_node does every `record_every` generations:

1. The sim node's parameters are set to the evolution's scenario and engine (service
   ``<sim_node>/set_parameters_atomically``), so its world is the one the candidates were
   evaluated in.
2. Every controller node matching `controller_nodes` gets the controller through its
   ``<node>/set_parameters`` service (parameter ``controller_values``).
3. A `Recorder` starts on the calling node (all visible topics, or `topics`).
4. ``reset_world`` (ResetWorld) builds the trial of the given seed; ``simulate_steps``
   (SimulateSteps, steps = 0) runs it to the end in lockstep.
5. The recording ends when the new TrialResult has arrived and every per-tick topic holds
   every tick of the trial (the sim, in lockstep, waited for the recorder's progress), or
   when nothing more arrives; the file is finished and `lost` names what it lacks.

The caller's node must be spun by an executor in another thread: every call here blocks on
futures that the executor completes.
"""
from __future__ import annotations

from dataclasses import dataclass
import fnmatch
from pathlib import Path
import threading
import time

from shepherd_sim.errors import ShepherdError


@dataclass
class GraphTrialResult:
    path: Path
    seed: int
    fitness: float
    success: float
    ticks: int
    missed_deadlines: int
    messages: int
    topics: dict          # topic -> messages
    size: int             # bytes
    seconds: float
    lost: list            # (topic, missing ticks, expected) per incomplete topic; [] = complete


def _wait(future, timeout: float, what: str):
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    if not done.wait(timeout):
        raise ShepherdError(f'no answer from {what} within {timeout:g} s')
    return future.result()


class GraphTrial:
    def __init__(self, node, *, sim_node: str = '/sim_node', reset_service: str = '/reset_world',
                 simulate_action: str = '/simulate_steps',
                 controller_nodes: str = '/shepherd_*/controller_node', topics=None,
                 graph_timeout: float = 30.0, trial_timeout: float = 600.0):
        from rcl_interfaces.srv import SetParametersAtomically
        from rclpy.action import ActionClient
        from shepherd_msgs.action import SimulateSteps
        from shepherd_msgs.srv import ResetWorld
        self.node = node
        self.sim_node = sim_node.rstrip('/')
        self.controller_nodes = controller_nodes
        self.topics = [t for t in (topics or []) if t] or None
        self.graph_timeout = graph_timeout
        self.trial_timeout = trial_timeout
        self.reset = node.create_client(ResetWorld, reset_service)
        self.sim_params = node.create_client(SetParametersAtomically,
                                             f'{self.sim_node}/set_parameters_atomically')
        self.simulate = ActionClient(node, SimulateSteps, simulate_action)
        self._param_clients: dict[str, object] = {}

    def controllers(self) -> list[str]:
        """Fully qualified names of the controller nodes in the graph, in robot order."""
        names = []
        for name, ns in self.node.get_node_names_and_namespaces():
            fqn = (ns.rstrip('/') + '/' + name) if ns != '/' else '/' + name
            if fnmatch.fnmatchcase(fqn, self.controller_nodes):
                names.append(fqn)

        def order(fqn):
            digits = ''.join(c for c in fqn.split('/')[-2] if c.isdigit()) if '/' in fqn else ''
            return (int(digits) if digits else 1 << 30, fqn)
        return sorted(names, key=order)

    def wait_for_graph(self, n_shepherds: int) -> list[str]:
        deadline = time.monotonic() + self.graph_timeout
        while True:
            ctrls = self.controllers()
            ready = (self.reset.service_is_ready() and self.sim_params.service_is_ready()
                     and self.simulate.server_is_ready() and len(ctrls) >= n_shepherds)
            if ready:
                return ctrls
            if time.monotonic() >= deadline:
                missing = [what for what, ok in (
                    (self.reset.srv_name, self.reset.service_is_ready()),
                    (self.sim_params.srv_name, self.sim_params.service_is_ready()),
                    ('simulate_steps action', self.simulate.server_is_ready()),
                    (f'{n_shepherds} controller nodes ({self.controller_nodes}, found '
                     f'{len(ctrls)})', len(ctrls) >= n_shepherds)) if not ok]
                raise ShepherdError('node graph not ready after '
                                    f'{self.graph_timeout:g} s: missing {", ".join(missing)}')
            time.sleep(0.1)

    def configure_sim(self, scenario, engine: str) -> None:
        from rcl_interfaces.srv import SetParametersAtomically
        from ..conversions import sim_parameters
        req = SetParametersAtomically.Request(parameters=sim_parameters(scenario, engine))
        res = _wait(self.sim_params.call_async(req), self.graph_timeout, self.sim_params.srv_name)
        if not res.result.successful:
            raise ShepherdError(f'{self.sim_node} refused the scenario: {res.result.reason}')

    def set_controller(self, names: list[str], values) -> None:
        from rcl_interfaces.srv import SetParameters
        from ..conversions import parameter_msg
        futures = []
        for name in names:
            client = self._param_clients.get(name)
            if client is None:
                client = self.node.create_client(SetParameters, f'{name}/set_parameters')
                self._param_clients[name] = client
            if not client.wait_for_service(timeout_sec=self.graph_timeout):
                raise ShepherdError(f'{name}/set_parameters is not available')
            req = SetParameters.Request(parameters=[parameter_msg('controller_values', values)])
            futures.append((name, client.call_async(req)))
        for name, fut in futures:
            res = _wait(fut, self.graph_timeout, f'{name}/set_parameters')
            bad = [r.reason for r in res.results if not r.successful]
            if bad:
                raise ShepherdError(f'{name} refused the controller: {bad[0]}')

    def run(self, scenario, engine: str, controller_values, seed: int, path) -> GraphTrialResult:
        """Configure, reset, run to the end and record; returns the trial's outcome."""
        from shepherd_msgs.action import SimulateSteps
        from shepherd_msgs.srv import ResetWorld
        from .completeness import trial_lost
        from .recorder import Recorder
        from ..commands.record import STOP_DRAIN_MAX, STOP_GRACE
        t0 = time.monotonic()
        ctrls = self.wait_for_graph(scenario.n_shepherds)
        self.configure_sim(scenario, engine)
        self.set_controller(ctrls, controller_values)
        recorder = Recorder(self.node, path, self.topics, stop_on='trial_result',
                            since_start=True)
        try:
            time.sleep(0.5)   # let the recorder's subscriptions match their publishers
            req = ResetWorld.Request(seed=int(seed), n_shepherds=scenario.n_shepherds,
                                     n_sheep=scenario.n_sheep,
                                     sensor_states=scenario.sensor_states,
                                     set_noise=True, noise_p=float(scenario.sensor_noise),
                                     noise_on=scenario.sensor_noise_on)
            res = _wait(self.reset.call_async(req), self.graph_timeout, self.reset.srv_name)
            if not res.success:
                raise ShepherdError(f'reset_world failed: {res.message}')
            handle = _wait(self.simulate.send_goal_async(SimulateSteps.Goal(steps=0)),
                           self.graph_timeout, 'simulate_steps')
            if not handle.accepted:
                raise ShepherdError('simulate_steps rejected the goal (a trial is running)')
            result = _wait(handle.get_result_async(), self.trial_timeout, 'simulate_steps')
            trial = result.result
            if not trial.success:
                raise ShepherdError(f'simulate_steps failed: {trial.message}')
            recorder.done.wait(5.0)   # the TrialResult message itself
            recorder.drain(lambda: trial_lost(recorder) == [], STOP_GRACE, STOP_DRAIN_MAX)
        finally:
            recorder.close()
        lost = trial_lost(recorder)
        counts = recorder.counts()
        t = trial.trial
        return GraphTrialResult(Path(path), int(seed), float(t.fitness), float(t.success_rate),
                                int(t.ticks), int(t.missed_deadlines), sum(counts.values()),
                                counts, Path(path).stat().st_size, time.monotonic() - t0,
                                [] if lost is None else lost)
