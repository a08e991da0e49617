"""sim_worker: evaluates controllers on seeded trials for a distributed evolution.

Serves the action `evaluate_trials` (shepherd_msgs/action/EvaluateTrials): a scenario (YAML,
'' = the worker's own), one controller and N trial seeds in; per seed the fitness F(T)
(Eq. 6) and the success rate out; feedback after every batch of trials. Trials run on the
in-process engine, so a result is bit-identical to the evolution's local evaluator. Start
one worker per host (or per core) in its own namespace; the evolution finds them all:

    sim_worker --ros-args -r __ns:=/shepherd_worker_1 -p jobs:=2

Goals are executed one at a time, in arrival order. The parameters (`WorkerConfig`) are read
once at start-up and are read-only; a bad one ends the worker with one line. A bad goal (its
scenario, controller or seeds) is aborted with a one-line message; a canceled goal stops
after the trial or batch under way; no goal ends the worker.
"""
from __future__ import annotations

from dataclasses import dataclass
import sys
import threading

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from shepherd_msgs.action import EvaluateTrials

from . import ros_params
from .config import coerce_fields, fields_of, param, ScenarioConfig, show, validate_fields
from .engines import check_scenario, ENGINES, make_engine
from .errors import ConfigError, ShepherdError
from .node_main import run_nodes
from .seeding import SEED_MAX

MAX_JOBS = 1024


@dataclass(frozen=True)
class WorkerConfig:
    """The worker's parameters."""

    scenario_file: str = param('', '', "scenario YAML of the goals that send none ('': the "
                               'default scenario)')
    engine: str = param('fast', '', 'physics engine of the trials', choices=ENGINES)
    jobs: int = param(0, '', 'threads (fast) or processes (pymunk, enki); 0: one per core',
                      lo=0, hi=MAX_JOBS)
    feedback_every: int = param(0, 'trials', 'feedback after every this many trials (fast; '
                                '0: every 8 x jobs); pymunk and enki: after every trial',
                                lo=0, hi=2 ** 31 - 1)

    @classmethod
    def from_values(cls, values: dict) -> 'WorkerConfig':
        cfg = cls(**coerce_fields(cls, values))
        validate_fields(cfg)
        return cfg


class _Canceled(Exception):
    pass


class SimWorker(Node):

    def __init__(self):
        super().__init__('sim_worker')
        specs = [ros_params.Spec(f.name, f, WorkerConfig) for f in fields_of(WorkerConfig)]
        for spec in specs:
            self.declare_parameter(spec.name, spec.field.default,
                                   ros_params.describe(spec, read_only=True))
        ros_params.check_overrides(self, [s.name for s in specs])
        self.config = WorkerConfig.from_values(
            {s.name: self.get_parameter(s.name).value for s in specs})
        self.batch = self.config.feedback_every
        self.default = ScenarioConfig.from_yaml(self.config.scenario_file) \
            if self.config.scenario_file else ScenarioConfig()
        check_scenario(self.config.engine, self.default)
        self.engine = make_engine(self.config.engine, self.config.jobs or None)
        self._scenarios: dict[str, ScenarioConfig] = {}
        self.warm_up()
        self._lock = threading.Lock()
        self.trials_done = 0
        self._server = ActionServer(self, EvaluateTrials, 'evaluate_trials', self.execute,
                                    goal_callback=lambda goal: GoalResponse.ACCEPT,
                                    cancel_callback=lambda goal: CancelResponse.ACCEPT)
        self.get_logger().info(f'serving evaluate_trials with the {self.config.engine} engine, '
                               f'{self.engine.jobs} thread(s)')

    def warm_up(self) -> None:
        """Load the compiled kernels before the action server is announced."""
        tiny = ScenarioConfig(n_shepherds=1, n_sheep=1, duration=self.default.world.control_period)
        self.engine.run(tiny, np.zeros(2 * tiny.sensor_states), [0])

    def scenario(self, text: str) -> ScenarioConfig:
        if not text.strip():
            return self.default
        if text not in self._scenarios:
            scenario = ScenarioConfig.from_yaml_text(text, 'scenario_yaml')
            check_scenario(self.config.engine, scenario)
            self._scenarios = {text: scenario}
        return self._scenarios[text]

    def execute(self, goal_handle):
        req = goal_handle.request
        with self._lock:
            try:
                result = self.evaluate(req, goal_handle)
            except _Canceled as done:
                goal_handle.canceled()
                return EvaluateTrials.Result(success=False, message=f'canceled after {done}')
            except ShepherdError as exc:
                message = ' '.join(str(exc).split())
                self.get_logger().warning(f'evaluate_trials goal refused: {message}')
                goal_handle.abort()
                return EvaluateTrials.Result(success=False, message=message)
            except Exception as exc:   # never the end of the worker
                message = f'internal error: {type(exc).__name__}: {" ".join(str(exc).split())}'
                self.get_logger().error(f'evaluate_trials goal failed: {message}')
                goal_handle.abort()
                return EvaluateTrials.Result(success=False, message=message)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            return EvaluateTrials.Result(success=False, message='canceled')
        goal_handle.succeed()
        return result

    def evaluate(self, req, goal_handle) -> EvaluateTrials.Result:
        scn = self.scenario(req.scenario_yaml)
        seeds = np.array(req.seeds, dtype=np.uint64)
        if seeds.size and int(seeds.max()) > SEED_MAX:
            raise ConfigError(f'seeds: {show(int(seeds.max()))} is not a trial seed; allowed: '
                              f'0 to {SEED_MAX} (< 2**63)')
        total = len(seeds)

        def progress(done):
            if goal_handle.is_cancel_requested:
                raise _Canceled(f'{done} of {total} trials')
            goal_handle.publish_feedback(EvaluateTrials.Feedback(done=done, total=total))

        if total == 0:
            return EvaluateTrials.Result(success=True, message='no trials')
        res = self.engine.run(scn, np.asarray(req.controller, dtype=float),
                              seeds.astype(np.int64), progress=progress,
                              chunk=self.batch or None)
        self.trials_done += total
        return EvaluateTrials.Result(fitness=res.fitness.tolist(),
                                     success_rate=res.success.tolist(), success=True,
                                     message=f'{total} trials')


def main(args=None):
    return run_nodes('sim_worker', lambda: [SimWorker()], args,
                     make_executor=lambda: MultiThreadedExecutor(num_threads=2))


if __name__ == '__main__':
    sys.exit(main())
