"""Limit analysis of the fast engine for bench_engines.py (benchmark code, not a test).

Three kinds of work make up most of a trial: contact pair resolutions, sensor object tests
(one per shepherd and other object each tick) and sheep force pairs (each sheep against the
agents it looks at). `count_work` counts them along one trial, `measure_engine` times the
engine's own kernels on a caged flock and `measure_vector_limit` times the same arithmetic
branch-free over independent arrays, where numba vectorises it: what the vector units allow.
`measure_engine` times the one-world kernels (kernels.py, the stepped World), `measure_lanes`
the lane-group kernels of the batch engine (lanes.py).
"""
from __future__ import annotations

import math
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

from numba import njit
import numpy as np

from shepherd_sim import kernels, lanes
from shepherd_sim.world import World

KINDS = ('pair resolutions', 'sensor object tests', 'force pairs')


def count_work(scn, table, seed):
    """Per trial: pair resolutions, sensor object tests, force pairs (the scalar kernels' work).

    Also returns the world at the middle of the trial (a caged flock for Table 1).
    """
    w = World(scn, seed)
    P = w.P
    m, N = P.m, P.m + P.n
    lim = 2.0 * P.r + P.contact_margin
    iu = np.triu_indices(N, 1)
    pairs = sensor = forces = 0
    middle = None
    while not w.done:
        if w.tick == P.ticks // 2:
            middle = (w.pos.copy(), w.theta.copy(), w.tick, table[w.readings()])
        pos = w.pos
        d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        if P.collisions:
            pairs += int((d[iu] < lim).sum()) * P.substeps * P.collision_iterations
        sensor += m * N                              # N - 1 agents and the goal per shepherd
        near = (d[m:, :m] <= P.range_shepherd).any(axis=1)
        forces += int(np.where(near & bool(P.fear_overrides), m, N - 1).sum())
        w.step(table[w.readings()])
    return (pairs, sensor, forces), middle


@njit
def _repeat_collide(pos, P, S, npairs, reps):
    for _ in range(reps):
        kernels.collide(pos, 1e9, 1e9, P, S.pairs, npairs, S.contact)


@njit
def _repeat_sense(pos, cs, key, tick, P, out, reps):
    for _ in range(reps):
        kernels.sense_all(pos, cs, tick, key, P, out)


@njit
def _repeat_forces(pos, cs, cmd, P, out, reps):
    for _ in range(reps):
        kernels.wheel_commands(pos, cs, cmd, P, out)


def _best_of(f, repeats=5):
    """Least CPU time of this thread over `repeats` calls (a shared core's waits excluded)."""
    best = math.inf
    for _ in range(repeats):
        t = time.thread_time()
        f()
        best = min(best, time.thread_time() - t)
    return best


@njit
def _repeat_collide_lanes(pos, P, S, reps):
    for _ in range(reps):
        lanes.collide_lanes(pos, 1e9, 1e9, P, S.pairs, S.npairs, S.active)


@njit
def _repeat_sense_lanes(pos, keys, tick, P, S, out, reps):
    for _ in range(reps):
        lanes.sense_lanes(pos, S.cs, tick, keys, P, S.best, S.kind, S.cost, out)


@njit
def _repeat_forces_lanes(pos, cmd, P, S, reps):
    for _ in range(reps):
        lanes.wheel_commands_lanes(pos, S.cs, cmd, P, S.fx, S.fy, S.feared, S.nominal)


def measure_lanes(scn, table, seeds, reps=4000):
    """Ns per item and world of the engine's lane kernels (one thread, a group of worlds).

    The group is the worlds of `seeds` at mid-trial.
    """
    from shepherd_sim.engines import make_engine
    P = kernels.kernel_params(scn)
    half = make_engine('fast', jobs=1).run(scn.replace(duration=scn.duration / 2),
                                           np.asarray(table)[:scn.sensor_states].ravel(), seeds)
    pos = np.ascontiguousarray(np.transpose(half.final_pos, (1, 2, 0)))
    theta = np.ascontiguousarray(half.final_theta.T)
    N, L = P.m + P.n, len(seeds)
    S = lanes.make_lane_scratch(N, L)
    S.cs[:, 0], S.cs[:, 1] = np.cos(theta), np.sin(theta)
    keys = np.arange(1, L + 1, dtype=np.uint64)
    out = np.zeros((P.m, L), np.int64)
    tick = P.ticks // 2
    _repeat_sense_lanes(pos, keys, tick, P, S, out, 1)
    cmd = np.ascontiguousarray(np.transpose(np.asarray(table)[out], (0, 2, 1)))
    lanes._lane_candidates(pos, P, S)
    _repeat_collide_lanes(pos.copy(), P, S, 1)
    _repeat_forces_lanes(pos, cmd, P, S, 1)
    t_pairs = _best_of(lambda: _repeat_collide_lanes(pos.copy(), P, S, reps))
    t_sense = _best_of(lambda: _repeat_sense_lanes(pos, keys, tick, P, S, out, reps))
    t_force = _best_of(lambda: _repeat_forces_lanes(pos, cmd, P, S, reps))
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)            # (N, N, L)
    near = (d[P.m:, :P.m] <= P.range_shepherd).any(axis=1)
    force_pairs = int(np.where(near & bool(P.fear_overrides), P.m, N - 1).sum())
    return (t_pairs * 1e9 / (reps * S.npairs.sum()), t_sense * 1e9 / (reps * L * P.m * N),
            t_force * 1e9 / (reps * force_pairs))


def measure_engine(scn, middle, reps=20000):
    """Ns per item of the one-world kernels (one thread) on the state `middle`."""
    pos, theta, tick, cmd = middle
    P = kernels.kernel_params(scn)
    N = P.m + P.n
    S = kernels.make_scratch(N)
    kernels.headings(theta, P, S.cs)
    key = np.uint64(1)
    npairs = kernels.contact_candidates(pos, P, S.pairs, S.contact)
    out = np.zeros(P.m, np.int64)
    cmd = np.ascontiguousarray(cmd, dtype=np.float64)
    # compile, then time
    _repeat_collide(pos.copy(), P, S, npairs, 1)
    _repeat_sense(pos, S.cs, key, tick, P, out, 1)
    _repeat_forces(pos, S.cs, cmd, P, S.nominal, 1)
    t_pairs = _best_of(lambda: _repeat_collide(pos.copy(), P, S, npairs, reps))
    t_sense = _best_of(lambda: _repeat_sense(pos, S.cs, key, tick, P, out, reps))
    t_force = _best_of(lambda: _repeat_forces(pos, S.cs, cmd, P, S.nominal, reps))
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    near = (d[P.m:, :P.m] <= P.range_shepherd).any(axis=1)
    force_pairs = int(np.where(near & bool(P.fear_overrides), P.m, N - 1).sum())
    return (t_pairs * 1e9 / (reps * max(npairs, 1)), t_sense * 1e9 / (reps * P.m * N),
            t_force * 1e9 / (reps * force_pairs)), npairs


# --- the same arithmetic, branch-free over independent items: what SIMD allows ---------------

@njit(error_model='numpy')
def _probe_pairs(xi, yi, xj, yj, dmin, reps):
    for _ in range(reps):
        for k in range(xi.shape[0]):
            dx = xj[k] - xi[k]
            dy = yj[k] - yi[k]
            d = math.sqrt(dx * dx + dy * dy)
            tiny = d < 1e-12
            dx = 1.0 if tiny else dx
            d = 1.0 if tiny else d
            push = max(0.5 * (dmin - d) / d, 0.0)
            xi[k] -= push * dx
            yi[k] -= push * dy
            xj[k] += push * dx
            yj[k] += push * dy


@njit(error_model='numpy')
def _probe_sensor(ox, oy, px, py, c, s, rho, t, best, reps):
    for _ in range(reps):
        for k in range(ox.shape[0]):
            wx = px[k] - ox[k]
            wy = py[k] - oy[k]
            along = wx * c[k] + wy * s[k]
            perp = abs(wx * s[k] - wy * c[k])
            d2 = wx * wx + wy * wy
            dist = math.sqrt(d2)
            seen = (along > 0.0) & (perp * (dist - rho * t) <= along * (rho + t * dist))
            depth = dist if seen else 1e300
            best[k] = min(best[k], depth)


@njit(error_model='numpy')
def _probe_forces(xi, yi, xk, yk, rng2, ck, fx, fy, reps):
    for _ in range(reps):
        for k in range(xi.shape[0]):
            dx = xi[k] - xk[k]
            dy = yi[k] - yk[k]
            d2 = dx * dx + dy * dy
            mag = ck / (d2 * math.sqrt(d2))
            use = (d2 <= rng2) & (d2 >= 1e-18)
            fx[k] += mag * dx if use else 0.0
            fy[k] += mag * dy if use else 0.0


def _vector_width(dispatcher):
    """Doubles per sqrt instruction in the compiled probe (8 zmm, 4 ymm, 2 xmm, 1 scalar)."""
    asm = '\n'.join(dispatcher.inspect_asm().values())
    widths = [{'zmm': 8, 'ymm': 4, 'xmm': 2}[r] for r in
              re.findall(r'vsqrtpd\s+[^\n]*?%(zmm|ymm|xmm)', asm)]
    if not widths:
        return 1 if 'sqrtsd' in asm else 0
    return max(widths)


def measure_vector_limit(n=1024, reps=4000):
    """Ns per item of each kind at full vector throughput on one thread, and the width used."""
    rng = np.random.default_rng(0)
    a = [rng.uniform(0, 0.3, n) for _ in range(8)]
    r = 0.037
    runs = (
        (_probe_pairs, lambda: _probe_pairs(a[0], a[1], a[2], a[3], 2 * r, reps)),
        (_probe_sensor, lambda: _probe_sensor(a[0], a[1], a[2], a[3], np.cos(a[4]),
                                              np.sin(a[4]), r, 0.1, a[5], reps)),
        (_probe_forces, lambda: _probe_forces(a[0], a[1], a[2], a[3], 0.01, 0.01, a[6], a[7],
                                              reps)))
    out = []
    for disp, f in runs:
        f()
        out.append((_best_of(f) * 1e9 / (n * reps), _vector_width(disp)))
    return out


COLD_SCRIPT = """
import time, sys
t = time.perf_counter()
c = time.process_time()
from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.engines import make_engine
from shepherd_sim.world import World
t_import = time.perf_counter() - t
cpu_import = time.process_time() - c
scn = ScenarioConfig(duration=1.0)
make_engine('fast').run(scn, paper.TABLE1, [1])
World(scn, 1).run(as_table(paper.TABLE1, 4))
print(t_import, time.perf_counter() - t, cpu_import)
"""


def cold_compile_seconds():
    """Compile the batch engine and the stepwise World into an empty numba cache.

    Returns (wall seconds, CPU seconds) of the compilation, imports excluded.
    """
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([sys.executable, '-c', COLD_SCRIPT], env=env, check=True,
                             capture_output=True, text=True).stdout.split()
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t_import, total, cpu_import = float(out[-3]), float(out[-2]), float(out[-1])
    cpu = c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime - cpu_import
    return total - t_import, cpu
