"""The batch kernel with worlds innermost: a group of L trials stepped together, one per lane.

State is laid out (agents, component, lane): pos (N, 2, L), theta (N, L), so every per-agent
operation (sensor, sheep forces, kinematics, wheel noise, fitness) is a loop over the L
worlds that numba compiles to vector instructions. Every lane does exactly the arithmetic of
the one-world kernels in kernels.py, in the same order: comparisons become selects, and a
skipped term keeps the old value instead of adding zero. Contacts stay one pair after another
in each world's own order (kernels.contact_candidates), but the L worlds' chains are
interleaved, so independent resolutions overlap in the pipeline. A trial's digits are
therefore those of `kernels.run_batch` and of a stepped `World`, whatever the lane group.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit, prange
import numpy as np

from . import kernels, paper
from .kernels import ContactWork, goal_at, stream_key, STREAM_WHEEL, uniform_pair

LANES = 8     # worlds per group: one AVX-512 vector of doubles
MIN_LANES = 4  # smaller groups, and flocks above kernels.SWEEP_MIN_AGENTS, run one world a thread

SIGHT_RAY, SIGHT_CONE, SIGHT_GENERAL = 0, 1, 2


@njit(cache=True, inline='always')
def _sight_mode(P):
    """Which branch-free form of kernels._sight applies (the same for every lane)."""
    if P.half_angle == 0.0:
        return SIGHT_RAY
    if P.tan_half_angle <= 0.99:
        return SIGHT_CONE
    return SIGHT_GENERAL


@njit(cache=True, inline='always')
def _sight_select(wx, wy, c, s, rho, mode, P):
    """kernels._sight as selects, for SIGHT_RAY and SIGHT_CONE (same value in every case).

    With tan(half_angle) <= 0.99 a disc not around the origin has dist > rho > rho t, so
    only the tangent test of the cone applies.
    """
    along = wx * c + wy * s
    perp = abs(wx * s - wy * c)
    d2 = wx * wx + wy * wy
    dist = math.sqrt(d2)
    if mode == SIGHT_RAY:
        seen = not (along <= 0.0 or perp > rho)
    else:
        t = P.tan_half_angle
        seen = not (along <= 0.0 or perp * (dist - rho * t) > along * (rho + t * dist))
    if P.depth_surface == 1:
        front = perp < rho and along > 0.0
        depth = along - math.sqrt(max(rho * rho - perp * perp, 0.0)) if front else dist - rho
    else:
        depth = dist
    d = depth if seen else math.inf
    return 0.0 if d2 <= rho * rho else d


@njit(cache=True, error_model='numpy')
def sense_lanes(pos, cs, tick, keys, P, best, kind, dgoal, out):
    """out[i, la] = reading of shepherd i in lane la, as kernels.sense_all.

    best, dgoal (L,) float and kind (L,) int64 are work arrays.
    """
    L = pos.shape[2]
    N = P.m + P.n
    gx, gy = goal_at(tick * P.period, P)
    mode = _sight_mode(P)
    off = P.origin_offset
    rho = P.r
    for i in range(P.m):
        for la in range(L):
            best[la] = math.inf
            kind[la] = 0
        for j in range(N):
            if j == i:
                continue
            kj = paper.SHEPHERD if j < P.m else paper.SHEEP
            if mode == SIGHT_GENERAL:
                for la in range(L):
                    c = cs[i, 0, la]
                    s = cs[i, 1, la]
                    d = kernels._sight(pos[i, 0, la] + off * c, pos[i, 1, la] + off * s, c, s,
                                       pos[j, 0, la], pos[j, 1, la], rho, P)
                    if d < best[la]:
                        best[la] = d
                        kind[la] = kj
                continue
            for la in range(L):
                c = cs[i, 0, la]
                s = cs[i, 1, la]
                wx = pos[j, 0, la] - (pos[i, 0, la] + off * c)
                wy = pos[j, 1, la] - (pos[i, 1, la] + off * s)
                d = _sight_select(wx, wy, c, s, rho, mode, P)
                closer = d < best[la]
                best[la] = d if closer else best[la]
                kind[la] = kj if closer else kind[la]
        for la in range(L):
            c = cs[i, 0, la]
            s = cs[i, 1, la]
            if mode == SIGHT_GENERAL:
                dgoal[la] = kernels._sight(pos[i, 0, la] + off * c, pos[i, 1, la] + off * s,
                                           c, s, gx, gy, P.goal_radius, P)
            else:
                dgoal[la] = _sight_select(gx - (pos[i, 0, la] + off * c),
                                          gy - (pos[i, 1, la] + off * s), c, s, P.goal_radius,
                                          mode, P)
        for la in range(L):
            out[i, la] = kernels.reading_of(kind[la], best[la], dgoal[la], i, keys[la], tick, P)


@njit(cache=True, inline='always')
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True, error_model='numpy')
def wheel_commands_lanes(pos, cs, cmd, P, fx, fy, feared, out):
    """kernels.wheel_commands in every lane; fx, fy (L,) float, feared (L,) bool work arrays."""
    L = pos.shape[2]
    N = P.m + P.n
    for i in range(P.m):
        for la in range(L):
            out[i, 0, la] = _clip(cmd[i, 0, la], -1.0, 1.0) * P.vmax_shepherd
            out[i, 1, la] = _clip(cmd[i, 1, la], -1.0, 1.0) * P.vmax_shepherd
    for i in range(P.m, N):
        if P.sheep_occlusion == 1:
            for la in range(L):
                fx[la], fy[la] = kernels.sheep_force(i, pos[:, :, la], P)
        else:
            _sheep_force_lanes(i, pos, P, fx, fy, feared)
        for la in range(L):
            c = cs[i, 0, la]
            s = cs[i, 1, la]
            Fx = fx[la]
            Fy = fy[la]
            f_fwd = c * Fx + s * Fy
            f_lat = -s * Fx + c * Fy
            lin = P.k1 * f_fwd * P.speed_unit + P.u
            ang = P.turn_sign * P.k2 * f_lat * P.speed_unit
            lin = P.sheep_min_speed if lin < P.sheep_min_speed else lin
            out[i, 0, la] = _clip(lin + ang, -P.vmax_sheep, P.vmax_sheep)
            out[i, 1, la] = _clip(lin - ang, -P.vmax_sheep, P.vmax_sheep)


@njit(cache=True, inline='always')
def _sheep_force_lanes(i, pos, P, fx, fy, feared):
    """kernels.sheep_force (without occlusion) in every lane: a skipped term leaves F as it is.

    A term that no lane uses (out of range everywhere) is not computed at all.
    """
    L = pos.shape[2]
    rng = P.range_shepherd
    ck = P.c_shepherd * P.force_unit * P.force_unit
    for la in range(L):
        fx[la] = 0.0
        fy[la] = 0.0
        feared[la] = False
    for k in range(P.m):
        some = 0
        for la in range(L):
            dx = pos[i, 0, la] - pos[k, 0, la]
            dy = pos[i, 1, la] - pos[k, 1, la]
            d2 = dx * dx + dy * dy
            near = not (dx > rng or dx < -rng or d2 > rng * rng)
            feared[la] = feared[la] or near
            some += 1 if near and not d2 < 1e-18 else 0
        if some == 0:
            continue                         # out of range in every lane: nothing to add
        for la in range(L):
            dx = pos[i, 0, la] - pos[k, 0, la]
            dy = pos[i, 1, la] - pos[k, 1, la]
            d2 = dx * dx + dy * dy
            near = not (dx > rng or dx < -rng or d2 > rng * rng)
            use = near and not d2 < 1e-18
            mag = ck / (d2 * math.sqrt(d2))
            fx[la] = fx[la] + mag * dx if use else fx[la]
            fy[la] = fy[la] + mag * dy if use else fy[la]
    all_feared = P.fear_overrides == 1
    for la in range(L):
        all_feared = all_feared and feared[la]
    if all_feared:
        return
    rng = P.range_sheep
    ck = P.c_sheep * P.force_unit * P.force_unit
    override = P.fear_overrides == 1
    for k in range(P.m, P.m + P.n):
        if k == i:
            continue
        some = 0
        for la in range(L):
            dx = pos[i, 0, la] - pos[k, 0, la]
            dy = pos[i, 1, la] - pos[k, 1, la]
            d2 = dx * dx + dy * dy
            some += 0 if (dx > rng or dx < -rng or d2 < 1e-18 or d2 > rng * rng
                          or (override and feared[la])) else 1
        if some == 0:
            continue
        for la in range(L):
            dx = pos[i, 0, la] - pos[k, 0, la]
            dy = pos[i, 1, la] - pos[k, 1, la]
            d2 = dx * dx + dy * dy
            use = not (dx > rng or dx < -rng or d2 < 1e-18 or d2 > rng * rng
                       or (override and feared[la]))
            mag = ck / (d2 * math.sqrt(d2))
            fx[la] = fx[la] + mag * dx if use else fx[la]
            fy[la] = fy[la] + mag * dy if use else fy[la]


@njit(cache=True, error_model='numpy')
def noisy_wheels_lanes(nominal, skeys, counter, P, out):
    """kernels.noisy_wheels in every lane; skeys[la] = the lane's wheel stream key."""
    L = nominal.shape[2]
    a = P.wheel_noise
    base = np.uint64(counter) * np.uint64(1 << 22)
    for i in range(P.m + P.n):
        for la in range(L):
            if a == 0.0:
                out[i, 0, la] = nominal[i, 0, la]
                out[i, 1, la] = nominal[i, 1, la]
            else:
                zl, zr = uniform_pair(skeys[la], base + np.uint64(i))
                out[i, 0, la] = nominal[i, 0, la] * (1.0 + a * (2.0 * zl - 1.0))
                out[i, 1, la] = nominal[i, 1, la] * (1.0 + a * (2.0 * zr - 1.0))


@njit(cache=True, error_model='numpy')
def prepare_motion_lanes(wheels, cs, P, motion):
    """kernels.prepare_motion in every lane: motion (N, 5, L)."""
    L = wheels.shape[2]
    for i in range(P.m + P.n):
        for la in range(L):
            v = 0.5 * (wheels[i, 0, la] + wheels[i, 1, la])
            w = (wheels[i, 1, la] - wheels[i, 0, la]) / P.axle
            ch, sh = kernels._rotation(0.5 * w * P.dt)
            c = cs[i, 0, la]
            sn = cs[i, 1, la]
            if P.midpoint == 1.0:
                hx = c * ch - sn * sh
                hy = sn * ch + c * sh
            else:
                hx = c
                hy = sn
            motion[i, 0, la] = v * P.dt * hx
            motion[i, 1, la] = v * P.dt * hy
            motion[i, 2, la] = ch * ch - sh * sh
            motion[i, 3, la] = 2.0 * ch * sh
            motion[i, 4, la] = w * P.dt


@njit(cache=True, error_model='numpy')
def integrate_lanes(pos, theta, cs, motion, P):
    """kernels.integrate (move, then turn heading and displacement) in every lane."""
    L = pos.shape[2]
    for i in range(P.m + P.n):
        for la in range(L):
            dx = motion[i, 0, la]
            dy = motion[i, 1, la]
            pos[i, 0, la] += dx
            pos[i, 1, la] += dy
            cf = motion[i, 2, la]
            sf = motion[i, 3, la]
            motion[i, 0, la] = dx * cf - dy * sf
            motion[i, 1, la] = dy * cf + dx * sf
            c = cs[i, 0, la]
            sn = cs[i, 1, la]
            cs[i, 0, la] = c * cf - sn * sf
            cs[i, 1, la] = sn * cf + c * sf
            theta[i, la] += motion[i, 4, la]


@njit(cache=True)
def collide_lanes(pos, gx, gy, P, pairs, npairs, active):
    """kernels.collide in every lane, the lanes' chains of pair resolutions interleaved.

    pairs (L, C, 2) and npairs (L,) from kernels.contact_candidates per lane; active (L,).
    """
    L = pos.shape[2]
    N = P.m + P.n
    dmin = 2.0 * P.r
    if P.collisions == 1:
        kmax = 0
        for la in range(L):
            active[la] = 1
            kmax = max(kmax, npairs[la])
        for _ in range(P.collision_iterations):
            for q in range(kmax):
                for la in range(L):
                    if q >= npairs[la] or not active[la] & 1:
                        continue
                    i = pairs[la, q, 0]
                    j = pairs[la, q, 1]
                    dx = pos[j, 0, la] - pos[i, 0, la]
                    dy = pos[j, 1, la] - pos[i, 1, la]
                    d = math.sqrt(dx * dx + dy * dy)
                    if d < 1e-12:
                        dx, dy, d = 1.0, 0.0, 1.0
                    push = max(0.5 * (dmin - d) / d, 0.0)
                    pos[i, 0, la] -= push * dx
                    pos[i, 1, la] -= push * dy
                    pos[j, 0, la] += push * dx
                    pos[j, 1, la] += push * dy
                    if push > 0.0:
                        active[la] |= 2
            more = False
            for la in range(L):
                active[la] = 1 if active[la] & 2 else 0    # another pass only where one moved
                more = more or active[la] == 1
            if not more:
                break
    if P.goal_solid == 1:
        gmin = P.r + P.goal_radius
        for i in range(N):
            for la in range(L):
                dx = pos[i, 0, la] - gx
                dy = pos[i, 1, la] - gy
                d2 = dx * dx + dy * dy
                if d2 < gmin * gmin:
                    d = math.sqrt(d2)
                    if d < 1e-12:
                        dx, dy, d = 1.0, 0.0, 1.0
                    pos[i, 0, la] = gx + dx / d * gmin
                    pos[i, 1, la] = gy + dy / d * gmin


@njit(cache=True, error_model='numpy')
def flock_cost_lanes(pos, gx, gy, P, cx, cy, out):
    """kernels.flock_cost in every lane: out (L,); cx, cy (L,) work arrays."""
    L = pos.shape[2]
    n = P.n
    for la in range(L):
        cx[la] = 0.0
        cy[la] = 0.0
    for i in range(P.m, P.m + n):
        for la in range(L):
            cx[la] += pos[i, 0, la]
            cy[la] += pos[i, 1, la]
    for la in range(L):
        cx[la] /= n
        cy[la] /= n
        out[la] = 0.0
    for i in range(P.m, P.m + n):
        for la in range(L):
            out[la] += (cx[la] - pos[i, 0, la]) ** 2 + (cy[la] - pos[i, 1, la]) ** 2
    for la in range(L):
        goal2 = (cx[la] - gx) ** 2 + (cy[la] - gy) ** 2
        out[la] = out[la] * goal2 / (4.0 * n * P.r * P.r) * P.fitness_scale


class LaneScratch(NamedTuple):
    """Work arrays of one lane group of L worlds, allocated once."""

    nominal: np.ndarray   # (N, 2, L) wheel speeds before noise
    wheels: np.ndarray    # (N, 2, L) wheel speeds after noise
    cs: np.ndarray        # (N, 2, L) cos, sin of the headings
    motion: np.ndarray    # (N, 5, L) as kernels.Scratch.motion
    pairs: np.ndarray     # (L, C, 2) each lane's contact candidates in resolution order
    npairs: np.ndarray    # (L,) their count
    order: np.ndarray     # (L, N) | contact work of each lane, as kernels.ContactWork
    found: np.ndarray     # (L, C, 2)
    first: np.ndarray     # (L, N + 1)
    cand: np.ndarray      # (L, C, 2)
    rounds: np.ndarray    # (L, C)
    next_free: np.ndarray  # (L, N)
    per_round: np.ndarray  # (L, 2 N + 2)
    nrounds: np.ndarray   # (L, 1)
    push: np.ndarray      # (L, 1, 3) unused by the candidates
    active: np.ndarray    # (L,) int64
    fx: np.ndarray        # (L,) float work arrays
    fy: np.ndarray
    feared: np.ndarray    # (L,) bool
    best: np.ndarray      # (L,) float
    kind: np.ndarray      # (L,) int64
    cost: np.ndarray      # (L,) f(t)


@njit(cache=True)
def make_lane_scratch(N, L):
    C = max(N * (N - 1) // 2, 1)
    order = np.empty((L, N), np.int64)
    for la in range(L):
        order[la] = np.arange(N)
    z = np.zeros
    return LaneScratch(z((N, 2, L)), z((N, 2, L)), z((N, 2, L)), z((N, 5, L)),
                       z((L, C, 2), np.int64), z(L, np.int64), order, z((L, C, 2), np.int64),
                       z((L, N + 1), np.int64), z((L, C, 2), np.int64), z((L, C), np.int64),
                       z((L, N), np.int64), z((L, 2 * N + 2), np.int64), z((L, 1), np.int64),
                       z((L, 1, 3)), z(L, np.int64), z(L), z(L), z(L, np.bool_), z(L),
                       z(L, np.int64), z(L))


@njit(cache=True, error_model='numpy')
def _lane_candidates(pos, P, S):
    """kernels.contact_candidates in every lane: S.pairs[la, :S.npairs[la]].

    Up to SWEEP_MIN_AGENTS robots every pair is tested in all lanes at once and appended to
    the lists of the lanes where it is close, which keeps each lane's (i, j) order.
    """
    L = pos.shape[2]
    N = P.m + P.n
    if N > kernels.SWEEP_MIN_AGENTS:
        for la in range(L):
            W = ContactWork(S.order[la], S.found[la], S.first[la], S.cand[la], S.rounds[la],
                            S.next_free[la], S.per_round[la], S.nrounds[la], S.push[la])
            S.npairs[la] = kernels.contact_candidates(pos[:, :, la], P, S.pairs[la], W)
        return
    lim = 2.0 * P.r + P.contact_margin
    lim2 = lim * lim
    close = S.kind
    for la in range(L):
        S.npairs[la] = 0
    for i in range(N):
        for j in range(i + 1, N):
            some = 0
            for la in range(L):
                dx = pos[j, 0, la] - pos[i, 0, la]
                dy = pos[j, 1, la] - pos[i, 1, la]
                c = 0 if dx >= lim or dx <= -lim or not dx * dx + dy * dy < lim2 else 1
                close[la] = c
                some += c
            if some == 0:
                continue
            for la in range(L):
                if close[la] == 1:
                    k = S.npairs[la]
                    S.cand[la, k, 0] = i
                    S.cand[la, k, 1] = j
                    S.npairs[la] = k + 1
    for la in range(L):
        W = ContactWork(S.order[la], S.found[la], S.first[la], S.cand[la], S.rounds[la],
                        S.next_free[la], S.per_round[la], S.nrounds[la], S.push[la])
        kernels.resolution_order(S.cand[la], S.npairs[la], N, S.pairs[la], W)


@njit(cache=True)
def advance_tick_lanes(pos, theta, cmd, skeys, tick, P, S):
    """kernels.advance_tick for every lane; f(tick + 1) of each lane in S.cost."""
    wheel_commands_lanes(pos, S.cs, cmd, P, S.fx, S.fy, S.feared, S.nominal)
    if P.collisions == 1:
        _lane_candidates(pos, P, S)
    else:
        S.npairs[:] = 0
    if P.noise_per_step == 0:
        noisy_wheels_lanes(S.nominal, skeys, tick, P, S.wheels)
        prepare_motion_lanes(S.wheels, S.cs, P, S.motion)
    for sub in range(P.substeps):
        if P.noise_per_step == 1:
            noisy_wheels_lanes(S.nominal, skeys, tick * P.substeps + sub, P, S.wheels)
            prepare_motion_lanes(S.wheels, S.cs, P, S.motion)
        integrate_lanes(pos, theta, S.cs, S.motion, P)
        gx, gy = goal_at(tick * P.period + (sub + 1) * P.dt, P)
        collide_lanes(pos, gx, gy, P, S.pairs, S.npairs, S.active)
    gx, gy = goal_at((tick + 1) * P.period, P)
    flock_cost_lanes(pos, gx, gy, P, S.fx, S.fy, S.cost)


@njit(cache=True)
def _run_group(w0, L, pos0, theta0, keys, tables, P, counts, frame_every, frames, out):
    N = P.m + P.n
    pos = np.empty((N, 2, L))
    theta = np.empty((N, L))
    skeys = np.empty(L, np.uint64)
    lkeys = np.empty(L, np.uint64)
    for la in range(L):
        lkeys[la] = keys[w0 + la]
        skeys[la] = stream_key(keys[w0 + la], STREAM_WHEEL)
        for i in range(N):
            pos[i, 0, la] = pos0[w0 + la, i, 0]
            pos[i, 1, la] = pos0[w0 + la, i, 1]
            theta[i, la] = theta0[w0 + la, i]
    S = make_lane_scratch(N, L)
    for i in range(N):
        for la in range(L):
            S.cs[i, 0, la] = math.cos(theta[i, la])
            S.cs[i, 1, la] = math.sin(theta[i, la])
    readings = np.zeros((P.m, L), np.int64)
    cmd = np.zeros((P.m, 2, L))
    fitness = np.zeros(L)
    record_counts = counts.shape[0] > 0
    record_frames = frames.shape[0] > 0
    for k in range(P.ticks):
        if record_frames and k % frame_every == 0:
            _frame(pos, theta, w0, k // frame_every, frames)
        sense_lanes(pos, S.cs, k, lkeys, P, S.best, S.kind, S.cost, readings)
        for i in range(P.m):
            for la in range(L):
                r = readings[i, la]
                cmd[i, 0, la] = tables[w0 + la, r, 0]
                cmd[i, 1, la] = tables[w0 + la, r, 1]
                if record_counts:
                    counts[w0 + la, k, r] += 1
        advance_tick_lanes(pos, theta, cmd, skeys, k, P, S)
        for la in range(L):
            fitness[la] += (k + 1) * S.cost[la]
    if record_frames and P.ticks % frame_every == 0:
        _frame(pos, theta, w0, P.ticks // frame_every, frames)
    gx, gy = goal_at(P.ticks * P.period, P)
    for la in range(L):
        w = w0 + la
        out[w, 0] = fitness[la]
        out[w, 1] = kernels.sheep_in_goal(pos[:, :, la], gx, gy, P)
        for i in range(N):
            out[w, 2 + 3 * i] = pos[i, 0, la]
            out[w, 3 + 3 * i] = pos[i, 1, la]
            out[w, 4 + 3 * i] = theta[i, la]


@njit(cache=True)
def _frame(pos, theta, w0, f, frames):
    for la in range(pos.shape[2]):
        for i in range(pos.shape[0]):
            frames[w0 + la, f, i, 0] = pos[i, 0, la]
            frames[w0 + la, f, i, 1] = pos[i, 1, la]
            frames[w0 + la, f, i, 2] = theta[i, la]


@njit(parallel=True, cache=True)
def run_batch(pos0, theta0, keys, tables, P, counts, frame_every, frames, out, lanes):
    """kernels.run_batch with worlds in groups of `lanes` (the last group may be smaller)."""
    W = pos0.shape[0]
    groups = (W + lanes - 1) // lanes
    for g in prange(groups):
        w0 = g * lanes
        _run_group(w0, min(lanes, W - w0), pos0, theta0, keys, tables, P, counts, frame_every,
                   frames, out)
