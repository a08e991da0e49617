"""Limit analysis of the fast engine for bench_engines.py (benchmark code, not a test).

`measure_phases` times every phase of the lane-group tick (lanes.py) on one thread, on a
group of caged flocks at mid-trial: the sensor, the controller lookup, sheep forces and wheel
commands, contact detection, wheel noise, motion preparation, integration and contact
resolution (each of the physics substeps) and the cost, and beside them a whole tick of the
engine, so that the phases' sum can be checked against it. `attainable` gives each phase the
least time this machine allows for the algorithm as it is: the sensor and the sheep forces
at full vector throughput (`measure_vector_limit`: the same arithmetic branch-free over
independent items, where numba vectorises it); contact detection, wheel noise, motion
preparation, integration, contact resolution and the cost as measured in native ports of
the engine's own code (`NATIVE_SOURCE`: C++, g++ -O3 -march=native without fused
multiply-adds, each port's digits checked equal to the engine's). The contact port resolves
each world's pairs one after another in their defined order, the lanes' chains interleaved as
in lanes.collide_lanes, so its time includes the dependent chain. The controller lookup has
no separate limit and counts at its measured time.
"""
from __future__ import annotations

import ctypes
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

from numba import njit
import numpy as np

from shepherd_sim import kernels, lanes

KINDS = ('pair resolutions', 'sensor object tests', 'force pairs')   # measure_vector_limit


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
        done = subprocess.run([sys.executable, '-c', COLD_SCRIPT], env=env,
                              capture_output=True, text=True)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ['no output'])[-1]
            raise SystemExit(f'the cold compile failed (exit {done.returncode}): {last}')
        out = done.stdout.split()
    t_import, total, cpu_import = float(out[-3]), float(out[-2]), float(out[-1])
    cpu = c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime - cpu_import
    return total - t_import, cpu


# --- every phase of the lane-group tick -------------------------------------------------------

PHASES = ('sensor', 'controller lookup', 'sheep forces, wheel commands', 'contact detection',
          'wheel noise', 'motion preparation', 'integration', 'contact resolution', 'cost')


@njit
def _repeat_lookup(readings, tables, cmd, reps):
    m, L = readings.shape
    for _ in range(reps):
        for i in range(m):
            for la in range(L):
                r = readings[i, la]
                cmd[i, 0, la] = tables[la, r, 0]
                cmd[i, 1, la] = tables[la, r, 1]


@njit
def _repeat_candidates(pos, P, S, reps):
    for _ in range(reps):
        lanes._lane_candidates(pos, P, S)


@njit
def _repeat_noise(S, skeys, tick, P, reps):
    for _ in range(reps):
        lanes.noisy_wheels_lanes(S.nominal, skeys, tick, P, S.wheels)


@njit
def _repeat_prepare(S, P, reps):
    for _ in range(reps):
        lanes.prepare_motion_lanes(S.wheels, S.cs, P, S.motion)


@njit
def _repeat_integrate(pos, theta, S, P, reps):
    for _ in range(reps):
        lanes.integrate_lanes(pos, theta, S.cs, S.motion, P)


@njit
def _repeat_cost(pos, P, S, fitness, reps):
    for k in range(reps):
        lanes.flock_cost_lanes(pos, 0.0, 0.0, P, S.fx, S.fy, S.cost)
        for la in range(pos.shape[2]):
            fitness[la] += (k + 1) * S.cost[la]


@njit
def _run_ticks(pos, theta, tables, skeys, lkeys, tick0, P, S, readings, cmd, fitness, reps):
    """`reps` whole ticks of lanes._run_group from tick0 (frames and counts left out)."""
    L = pos.shape[2]
    for k in range(tick0, tick0 + reps):
        lanes.sense_lanes(pos, S.cs, k, lkeys, P, S.best, S.kind, S.cost, readings)
        for i in range(P.m):
            for la in range(L):
                r = readings[i, la]
                cmd[i, 0, la] = tables[la, r, 0]
                cmd[i, 1, la] = tables[la, r, 1]
        lanes.advance_tick_lanes(pos, theta, cmd, skeys, k, P, S)
        for la in range(L):
            fitness[la] += (k + 1) * S.cost[la]


NATIVE_SOURCE = r"""
#include <cmath>
#include <cstdint>
// Native ports of the lane-group phases of lanes.py, line by line and in the same order of
// operations (built with -ffp-contract=off: no fused multiply-adds), so their digits equal
// the engine's. Layouts as the numba arrays: pos (N, 2, L), pairs (L, C, 2), ...
typedef int64_t i64;
typedef uint64_t u64;

static inline u64 splitmix64(u64 z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

extern "C" void noisy_wheels(const double *nominal, const u64 *skeys, i64 counter, i64 N,
                             i64 L, double a, double *out, i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep) {
    u64 base = (u64)counter * (u64)(1 << 22);
    for (i64 i = 0; i < N; ++i)
      for (i64 la = 0; la < L; ++la) {
        u64 z = splitmix64(skeys[la] + (base + (u64)i) * 0x9E3779B97F4A7C15ULL);
        double zl = (double)(z >> 32) * (1.0 / 4294967296.0);
        double zr = (double)(z & 0xFFFFFFFFULL) * (1.0 / 4294967296.0);
        out[(i * 2) * L + la] = nominal[(i * 2) * L + la] * (1.0 + a * (2.0 * zl - 1.0));
        out[(i * 2 + 1) * L + la] = nominal[(i * 2 + 1) * L + la] * (1.0 + a * (2.0 * zr - 1.0));
      }
  }
}

extern "C" void prepare_motion(const double *wheels, const double *cs, i64 N, i64 L,
                               double axle, double dt, i64 midpoint, double *motion, i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep)
    for (i64 i = 0; i < N; ++i)
      for (i64 la = 0; la < L; ++la) {
        double wl = wheels[(i * 2) * L + la], wr = wheels[(i * 2 + 1) * L + la];
        double v = 0.5 * (wl + wr);
        double w = (wr - wl) / axle;
        double x = 0.5 * w * dt, ch, sh;
        if (std::fabs(x) > 0.1) {
          ch = std::cos(x);
          sh = std::sin(x);
        } else {
          double x2 = x * x;
          ch = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0))));
          sh = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0))));
        }
        double c = cs[(i * 2) * L + la], sn = cs[(i * 2 + 1) * L + la], hx = c, hy = sn;
        if (midpoint) {
          hx = c * ch - sn * sh;
          hy = sn * ch + c * sh;
        }
        double *mo = motion + (i * 5) * L + la;
        mo[0] = v * dt * hx;
        mo[L] = v * dt * hy;
        mo[2 * L] = ch * ch - sh * sh;
        mo[3 * L] = 2.0 * ch * sh;
        mo[4 * L] = w * dt;
      }
}

extern "C" void integrate(double *pos, double *theta, double *cs, double *motion, i64 N, i64 L,
                          i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep)
    for (i64 i = 0; i < N; ++i)
      for (i64 la = 0; la < L; ++la) {
        double *mo = motion + (i * 5) * L + la;
        double dx = mo[0], dy = mo[L];
        pos[(i * 2) * L + la] += dx;
        pos[(i * 2 + 1) * L + la] += dy;
        double cf = mo[2 * L], sf = mo[3 * L];
        mo[0] = dx * cf - dy * sf;
        mo[L] = dy * cf + dx * sf;
        double c = cs[(i * 2) * L + la], sn = cs[(i * 2 + 1) * L + la];
        cs[(i * 2) * L + la] = c * cf - sn * sf;
        cs[(i * 2 + 1) * L + la] = sn * cf + c * sf;
        theta[i * L + la] += mo[4 * L];
      }
}

// lanes._lane_candidates (every pair tested, N <= SWEEP_MIN_AGENTS), then
// kernels.resolution_order per lane
extern "C" void candidates(const double *pos, i64 N, i64 L, i64 C, double lim, i64 *cand,
                           i64 *npairs, i64 *close, i64 *rounds, i64 *next_free, i64 *per_round,
                           i64 *nrounds, i64 *pairs, i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep) {
    double lim2 = lim * lim;
    for (i64 la = 0; la < L; ++la) npairs[la] = 0;
    for (i64 i = 0; i < N; ++i)
      for (i64 j = i + 1; j < N; ++j) {
        i64 some = 0;
        for (i64 la = 0; la < L; ++la) {
          double dx = pos[(j * 2) * L + la] - pos[(i * 2) * L + la];
          double dy = pos[(j * 2 + 1) * L + la] - pos[(i * 2 + 1) * L + la];
          i64 c = (dx >= lim || dx <= -lim || !(dx * dx + dy * dy < lim2)) ? 0 : 1;
          close[la] = c;
          some += c;
        }
        if (some == 0) continue;
        for (i64 la = 0; la < L; ++la)
          if (close[la] == 1) {
            i64 k = npairs[la];
            cand[(la * C + k) * 2] = i;
            cand[(la * C + k) * 2 + 1] = j;
            npairs[la] = k + 1;
          }
      }
    for (i64 la = 0; la < L; ++la) {
      i64 *cd = cand + la * C * 2, *rnd = rounds + la * C, *nf = next_free + la * N;
      i64 *pr = per_round + la * (2 * N + 2), *pa = pairs + la * C * 2, k = npairs[la];
      for (i64 i = 0; i < N; ++i) nf[i] = 0;
      i64 nr = 0;
      for (i64 q = 0; q < k; ++q) {
        i64 i = cd[2 * q], j = cd[2 * q + 1];
        i64 r = nf[i] > nf[j] ? nf[i] : nf[j];
        rnd[q] = r;
        nf[i] = r + 1;
        nf[j] = r + 1;
        if (r + 1 > nr) nr = r + 1;
      }
      for (i64 r = 0; r < nr + 1; ++r) pr[r] = 0;
      for (i64 q = 0; q < k; ++q) pr[rnd[q] + 1] += 1;
      for (i64 r = 0; r < nr; ++r) pr[r + 1] += pr[r];
      for (i64 q = 0; q < k; ++q) {
        i64 r = rnd[q], o = pr[r];
        pa[2 * o] = cd[2 * q];
        pa[2 * o + 1] = cd[2 * q + 1];
        pr[r] = o + 1;
      }
      nrounds[la] = nr;
    }
  }
}

// lanes.collide_lanes without the solid goal: the lanes' chains interleaved, each lane's pairs
// one after another in their defined order
extern "C" void collide(double *pos, i64 L, const i64 *pairs, i64 C, const i64 *npairs,
                        i64 iterations, double dmin, i64 *active, i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep) {
    i64 kmax = 0;
    for (i64 la = 0; la < L; ++la) {
      active[la] = 1;
      kmax = npairs[la] > kmax ? npairs[la] : kmax;
    }
    for (i64 it = 0; it < iterations; ++it) {
      for (i64 q = 0; q < kmax; ++q)
        for (i64 la = 0; la < L; ++la) {
          if (q >= npairs[la] || !(active[la] & 1)) continue;
          const i64 *pq = pairs + (la * C + q) * 2;
          double *xi = pos + pq[0] * 2 * L + la, *yi = xi + L;
          double *xj = pos + pq[1] * 2 * L + la, *yj = xj + L;
          double dx = *xj - *xi, dy = *yj - *yi;
          double d = std::sqrt(dx * dx + dy * dy);
          if (d < 1e-12) { dx = 1.0; dy = 0.0; d = 1.0; }
          double push = 0.5 * (dmin - d) / d;
          push = 0.0 > push ? 0.0 : push;          // Python's max(push, 0.0)
          *xi -= push * dx;
          *yi -= push * dy;
          *xj += push * dx;
          *yj += push * dy;
          if (push > 0.0) active[la] |= 2;
        }
      bool more = false;
      for (i64 la = 0; la < L; ++la) {
        active[la] = (active[la] & 2) ? 1 : 0;
        more = more || active[la] == 1;
      }
      if (!more) break;
    }
  }
}

// lanes.flock_cost_lanes
extern "C" void cost(const double *pos, double gx, double gy, i64 m, i64 n, i64 L, double r,
                     double scale, double *cx, double *cy, double *out, i64 reps) {
  for (i64 rep = 0; rep < reps; ++rep) {
    for (i64 la = 0; la < L; ++la) { cx[la] = 0.0; cy[la] = 0.0; }
    for (i64 i = m; i < m + n; ++i)
      for (i64 la = 0; la < L; ++la) {
        cx[la] += pos[(i * 2) * L + la];
        cy[la] += pos[(i * 2 + 1) * L + la];
      }
    for (i64 la = 0; la < L; ++la) { cx[la] /= n; cy[la] /= n; out[la] = 0.0; }
    for (i64 i = m; i < m + n; ++i)
      for (i64 la = 0; la < L; ++la) {
        double ax = cx[la] - pos[(i * 2) * L + la], ay = cy[la] - pos[(i * 2 + 1) * L + la];
        out[la] += ax * ax + ay * ay;
      }
    for (i64 la = 0; la < L; ++la) {
      double bx = cx[la] - gx, by = cy[la] - gy;
      double goal2 = bx * bx + by * by;
      out[la] = out[la] * goal2 / (4.0 * n * r * r) * scale;
    }
  }
}
"""
NATIVE_FLAGS = ('-O3', '-march=native', '-ffp-contract=off', '-shared', '-fPIC')
NATIVE_PHASES = ('contact detection', 'wheel noise', 'motion preparation', 'integration',
                 'contact resolution', 'cost')


def native_library(workdir):
    """Compile NATIVE_SOURCE with g++ into workdir; the ctypes library, or None without g++."""
    gxx = shutil.which('g++')
    if gxx is None:
        return None
    src = os.path.join(workdir, 'phases.cpp')
    lib = os.path.join(workdir, 'phases.so')
    with open(src, 'w') as f:
        f.write(NATIVE_SOURCE)
    subprocess.run([gxx, *NATIVE_FLAGS, src, '-o', lib], check=True)
    return ctypes.CDLL(lib)


def _ptr(a):
    return ctypes.c_void_p(a.ctypes.data)


def native_calls(lib, P, S, L, tick):
    """Per native phase: f(pos, theta, reps) running it on the lane scratch S."""
    N = P.m + P.n
    C = S.pairs.shape[1]
    i64, dbl = ctypes.c_int64, ctypes.c_double
    lim = 2.0 * P.r + P.contact_margin
    skeys = None

    def noise(pos, theta, reps):
        lib.noisy_wheels(_ptr(S.nominal), _ptr(skeys), i64(tick), i64(N), i64(L),
                         dbl(P.wheel_noise), _ptr(S.wheels), i64(reps))

    def prepare(pos, theta, reps):
        lib.prepare_motion(_ptr(S.wheels), _ptr(S.cs), i64(N), i64(L), dbl(P.axle), dbl(P.dt),
                           i64(int(P.midpoint == 1.0)), _ptr(S.motion), i64(reps))

    def integrate(pos, theta, reps):
        lib.integrate(_ptr(pos), _ptr(theta), _ptr(S.cs), _ptr(S.motion), i64(N), i64(L),
                      i64(reps))

    def candidates(pos, theta, reps):
        lib.candidates(_ptr(pos), i64(N), i64(L), i64(C), dbl(lim), _ptr(S.cand),
                       _ptr(S.npairs), _ptr(S.kind), _ptr(S.rounds), _ptr(S.next_free),
                       _ptr(S.per_round), _ptr(S.nrounds), _ptr(S.pairs), i64(reps))

    def collide(pos, theta, reps):
        lib.collide(_ptr(pos), i64(L), _ptr(S.pairs), i64(C), _ptr(S.npairs),
                    i64(P.collision_iterations), dbl(2.0 * P.r), _ptr(S.active), i64(reps))

    def cost(pos, theta, reps):
        lib.cost(_ptr(pos), dbl(0.0), dbl(0.0), i64(P.m), i64(P.n), i64(L), dbl(P.r),
                 dbl(P.fitness_scale), _ptr(S.fx), _ptr(S.fy), _ptr(S.cost), i64(reps))

    def set_keys(k):
        nonlocal skeys
        skeys = k
    return {'contact detection': candidates, 'wheel noise': noise,
            'motion preparation': prepare, 'integration': integrate,
            'contact resolution': collide, 'cost': cost}, set_keys


def mid_trial_group(scn, table, seeds):
    """Lane-group state of the trials `seeds` at mid-trial: pos (N, 2, L), theta (N, L), tick."""
    from shepherd_sim.engines import make_engine
    half = make_engine('fast', jobs=1).run(scn.replace(duration=scn.duration / 2),
                                           np.asarray(table)[:scn.sensor_states].ravel(), seeds)
    pos = np.ascontiguousarray(np.transpose(half.final_pos, (1, 2, 0)))
    theta = np.ascontiguousarray(half.final_theta.T)
    return pos, theta, kernels.kernel_params(scn).ticks // 2


def measure_phases(scn, table, seeds, reps=2000, workdir=None):
    """Ns per world and tick of every phase of the lane-group tick, and of a whole tick.

    One thread, the worlds of `seeds` (one lane group) at mid-trial. Returns a dict: phase ->
    ns, 'whole tick' -> ns, 'native' -> {phase: ns of its native port} (empty without g++),
    'native digits equal' -> {phase: bool}, and the work per world and tick: 'sensor tests',
    'force pairs', 'contact pairs' (pair resolutions, every substep).
    """
    P = kernels.kernel_params(scn)
    if P.collisions != 1 or P.goal_solid == 1:
        raise ValueError('the phase analysis needs Enki contacts and a goal that is not solid')
    pos0, theta0, tick = mid_trial_group(scn, table, seeds)
    N, L = P.m + P.n, len(seeds)
    tables = np.ascontiguousarray(np.repeat(np.asarray(table, float)[None], L, axis=0))
    keys = np.arange(1, L + 1, dtype=np.uint64)
    skeys = np.array([kernels.stream_key(k, kernels.STREAM_WHEEL) for k in keys], np.uint64)

    def fresh():
        S = lanes.make_lane_scratch(N, L)
        S.cs[:, 0], S.cs[:, 1] = np.cos(theta0), np.sin(theta0)
        return pos0.copy(), theta0.copy(), S

    pos, theta, S = fresh()
    readings = np.zeros((P.m, L), np.int64)
    cmd = np.zeros((P.m, 2, L))
    fitness = np.zeros(L)
    # one tick's inputs for every phase, in the engine's order (and every kernel compiled)
    _repeat_sense_lanes(pos, keys, tick, P, S, readings, 1)
    _repeat_lookup(readings, tables, cmd, 1)
    _repeat_forces_lanes(pos, cmd, P, S, 1)
    _repeat_candidates(pos, P, S, 1)
    _repeat_noise(S, skeys, tick, P, 1)
    _repeat_prepare(S, P, 1)
    before = pos.copy()
    _repeat_integrate(pos, theta, S, P, 1)
    moved = pos.copy()                          # the state contact resolution starts from
    pos[:] = before
    _repeat_cost(pos, P, S, fitness, 1)
    t = {}
    t['sensor'] = _best_of(lambda: _repeat_sense_lanes(pos, keys, tick, P, S, readings, reps))
    t['controller lookup'] = _best_of(lambda: _repeat_lookup(readings, tables, cmd, reps))
    t['sheep forces, wheel commands'] = _best_of(
        lambda: _repeat_forces_lanes(pos, cmd, P, S, reps))
    t['contact detection'] = _best_of(lambda: _repeat_candidates(pos, P, S, reps))
    t['wheel noise'] = _best_of(lambda: _repeat_noise(S, skeys, tick, P, reps))
    t['motion preparation'] = _best_of(lambda: _repeat_prepare(S, P, reps))
    work = S.motion.copy(), S.cs.copy()
    t['integration'] = P.substeps * _best_of(
        lambda: _repeat_integrate(pos.copy(), theta.copy(), S, P, reps))
    S.motion[:], S.cs[:] = work
    t['contact resolution'] = P.substeps * _best_of(
        lambda: _repeat_collide_lanes(moved.copy(), P, S, reps))
    t['cost'] = _best_of(lambda: _repeat_cost(pos, P, S, fitness, reps))
    out = {k: v * 1e9 / (reps * L) for k, v in t.items()}

    def whole():
        p, th, s = fresh()
        _run_ticks(p, th, tables, skeys, keys, tick, P, s, readings, cmd, fitness, reps)
    _run_ticks(*fresh()[:2], tables, skeys, keys, tick, P, fresh()[2], readings, cmd, fitness,
               1)
    out['whole tick'] = _best_of(whole) * 1e9 / (reps * L)

    out['native'], out['native digits equal'] = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        lib = native_library(workdir or tmp)
        if lib is not None:
            _native_phases(lib, P, S, L, tick, skeys, pos0, theta0, moved, reps, out)
    near = (np.linalg.norm(pos0[:, None] - pos0[None], axis=2)[P.m:, :P.m]
            <= P.range_shepherd).any(axis=1)                        # (n, L)
    out['sensor tests'] = P.m * N
    out['force pairs'] = float(np.where(near & bool(P.fear_overrides), P.m, N - 1).sum()) / L
    out['contact pairs'] = float(S.npairs.mean()) * P.substeps * P.collision_iterations
    return out


def _native_phases(lib, P, S, L, tick, skeys, pos0, theta0, moved, reps, out):
    """Check each native port's digits against the engine's phase, then time it."""
    calls, set_keys = native_calls(lib, P, S, L, tick)
    set_keys(skeys)
    numba_calls = {
        'contact detection': lambda p, th: lanes._lane_candidates(p, P, S),
        'wheel noise': lambda p, th: lanes.noisy_wheels_lanes(S.nominal, skeys, tick, P,
                                                              S.wheels),
        'motion preparation': lambda p, th: lanes.prepare_motion_lanes(S.wheels, S.cs, P,
                                                                       S.motion),
        'integration': lambda p, th: lanes.integrate_lanes(p, th, S.cs, S.motion, P),
        'contact resolution': lambda p, th: lanes.collide_lanes(p, 1e9, 1e9, P, S.pairs,
                                                                S.npairs, S.active),
        'cost': lambda p, th: lanes.flock_cost_lanes(p, 0.0, 0.0, P, S.fx, S.fy, S.cost)}
    outputs = ('pairs', 'npairs', 'wheels', 'motion', 'cs', 'cost')
    for ph in NATIVE_PHASES:
        start = moved if ph == 'contact resolution' else pos0
        saved = {k: getattr(S, k).copy() for k in outputs}
        results = []
        for f in (numba_calls[ph], lambda p, th: calls[ph](p, th, 1)):
            for k, v in saved.items():
                getattr(S, k)[:] = v
            p, th = start.copy(), theta0.copy()
            f(p, th)
            results.append([p, th] + [getattr(S, k).copy() for k in outputs])
        for k, v in saved.items():
            getattr(S, k)[:] = v
        out['native digits equal'][ph] = all(
            np.array_equal(x.view(np.uint8), y.view(np.uint8)) for x, y in zip(*results))
        steps = P.substeps if ph in ('integration', 'contact resolution') else 1
        p, th = start.copy(), theta0.copy()
        out['native'][ph] = steps * _best_of(lambda: calls[ph](p, th, reps)) * 1e9 / (reps * L)
        for k, v in saved.items():
            getattr(S, k)[:] = v


def attainable(phases, vector):
    """Per phase the least ns per world and tick this machine allows for the algorithm as is.

    vector: measure_vector_limit()'s (ns, width) per KINDS item. Sensor and sheep forces at
    vector throughput, the phases with a native port (NATIVE_PHASES) as measured in it, the
    controller lookup (and, without g++, every phase) at its measured time. Returns
    {phase: (ns, source)}.
    """
    (_, _), (sense_ns, _), (force_ns, _) = vector
    out = {}
    for ph in PHASES:
        out[ph] = (phases[ph], 'measured (no separate limit)')
    out['sensor'] = (min(phases['sensor'], sense_ns * phases['sensor tests']),
                     'vector throughput')
    out['sheep forces, wheel commands'] = (
        min(phases['sheep forces, wheel commands'], force_ns * phases['force pairs']),
        'vector throughput')
    for ph, ns in phases['native'].items():
        src = 'native port' + (', dependent chain included' if ph == 'contact resolution'
                               else '')
        out[ph] = (min(ns, phases[ph]), src)
    return out


def machine() -> str:
    """Cores, CPU model and widest vector instruction set (from /proc/cpuinfo), load average."""
    model, flags = 'unknown CPU', ''
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                key, _, value = line.partition(':')
                if key.strip() == 'model name' and model == 'unknown CPU':
                    model = value.strip()
                elif key.strip() == 'flags' and not flags:
                    flags = value.split()
    except OSError:
        pass
    isa = next((name for flag, name in (('avx512f', 'AVX-512'), ('avx2', 'AVX2'),
                                        ('sse4_2', 'SSE4.2')) if flag in flags), 'scalar')
    return (f'{os.cpu_count()} cores, {model}, {isa}; load average '
            f'{os.getloadavg()[0]:.2f} (quote figures only below 0.5)')


def print_phases(scn, table, seeds, reps=2000):
    """Print the phase table: measured ns per world and tick, attainable ns, and the shares."""
    phases = measure_phases(scn, table, seeds, reps)
    vector = measure_vector_limit()
    limit = attainable(phases, vector)
    whole = phases['whole tick']
    total = sum(phases[ph] for ph in PHASES)
    best = sum(ns for ns, _ in limit.values())
    print(f'every phase of the lane-group tick ({len(seeds)} worlds, one thread, mid-trial; '
          f'per world and tick: {phases["sensor tests"]} sensor tests, '
          f'{phases["force pairs"]:.0f} force pairs, {phases["contact pairs"]:.0f} pair '
          'resolutions):')
    native = phases['native']
    print(f'  {"phase":30s} {"engine ns":>10s} {"share":>6s} {"native ns":>10s} '
          f'{"attainable ns":>13s}  source')
    for ph in PHASES:
        ns, src = limit[ph]
        nat = f'{native[ph]:10.0f}' if ph in native else f'{"":10s}'
        print(f'  {ph:30s} {phases[ph]:10.0f} {100 * phases[ph] / total:5.1f}% {nat} '
              f'{ns:13.0f}  {src}')
    print(f'  {"sum of the phases":30s} {total:10.0f} {100.0:5.1f}% {"":10s} {best:13.0f}')
    print(f'  whole tick, measured as one: {whole:.0f} ns ({100 * total / whole:.0f} % of it is '
          'the sum of the phases timed one by one)')
    if not native:
        print("  no g++: no native ports; those phases counted at the engine's time")
    else:
        port = total - sum(phases[ph] - native[ph] for ph in native)
        equal = all(phases['native digits equal'].values())
        print(f'  native ports of {", ".join(native)}: digits equal to the engine\'s: {equal}; '
              f'speed-up of a tick with them {total / port:.2f}x')
        print(f'  contact resolution: numba {phases["contact resolution"]:.0f} ns, native '
              f'{native["contact resolution"]:.0f} ns '
              f'({phases["contact resolution"] / native["contact resolution"]:.2f}x); '
              f'{native["contact resolution"] / phases["contact pairs"]:.2f} ns per pair with '
              f'the dependent chain, against {vector[0][0]:.2f} ns for independent pairs')
    print(f'the engine runs at {100 * best / total:.0f} % of the attainable speed '
          f'({total:.0f} ns per world and tick against {best:.0f} ns attainable)')
    return phases, limit


def main():
    """Print the machine, the date and the phase table of the paper's scenario."""
    import argparse
    from shepherd_sim import paper
    from shepherd_sim.config import ScenarioConfig
    from shepherd_sim.controller_table import as_table
    from shepherd_sim.seeding import trial_seeds
    ap = argparse.ArgumentParser(description="every phase of the fast engine's lane-group "
                                 'tick against what the machine allows')
    ap.add_argument('--reps', type=int, default=2000, help='ticks per timing (default: 2000)')
    args = ap.parse_args()
    print(machine())
    print(f'date: {time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}')
    scn = ScenarioConfig()
    print_phases(scn, as_table(paper.TABLE1, scn.sensor_states), trial_seeds(1, lanes.LANES),
                 args.reps)


if __name__ == '__main__':
    main()
