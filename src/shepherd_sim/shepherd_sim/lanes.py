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
from .kernels import (ContactWork, STREAM_SENSOR, STREAM_WHEEL, goal_at, stream_key,
                      uniform_pair)

LANES = 8     # worlds per group: one AVX-512 vector of doubles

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
    """out[i, l] = reading of shepherd i in lane l, as kernels.sense_all.

    best, dgoal (L,) float and kind (L,) int64 are work arrays.
    """
    L = pos.shape[2]
    N = P.m + P.n
    gx, gy = goal_at(tick * P.period, P)
    mode = _sight_mode(P)
    off = P.origin_offset
    rho = P.r
    for i in range(P.m):
        for l in range(L):
            best[l] = math.inf
            kind[l] = 0
        for j in range(N):
            if j == i:
                continue
            kj = paper.SHEPHERD if j < P.m else paper.SHEEP
            if mode == SIGHT_GENERAL:
                for l in range(L):
                    c = cs[i, 0, l]
                    s = cs[i, 1, l]
                    d = kernels._sight(pos[i, 0, l] + off * c, pos[i, 1, l] + off * s, c, s,
                                       pos[j, 0, l], pos[j, 1, l], rho, P)
                    if d < best[l]:
                        best[l] = d
                        kind[l] = kj
                continue
            for l in range(L):
                c = cs[i, 0, l]
                s = cs[i, 1, l]
                wx = pos[j, 0, l] - (pos[i, 0, l] + off * c)
                wy = pos[j, 1, l] - (pos[i, 1, l] + off * s)
                d = _sight_select(wx, wy, c, s, rho, mode, P)
                closer = d < best[l]
                best[l] = d if closer else best[l]
                kind[l] = kj if closer else kind[l]
        for l in range(L):
            c = cs[i, 0, l]
            s = cs[i, 1, l]
            if mode == SIGHT_GENERAL:
                dgoal[l] = kernels._sight(pos[i, 0, l] + off * c, pos[i, 1, l] + off * s, c, s,
                                          gx, gy, P.goal_radius, P)
            else:
                dgoal[l] = _sight_select(gx - (pos[i, 0, l] + off * c),
                                         gy - (pos[i, 1, l] + off * s), c, s, P.goal_radius,
                                         mode, P)
        for l in range(L):
            out[i, l] = kernels.reading_of(kind[l], best[l], dgoal[l], i, keys[l], tick, P)


@njit(cache=True, inline='always')
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True, error_model='numpy')
def wheel_commands_lanes(pos, cs, cmd, P, fx, fy, feared, out):
    """kernels.wheel_commands in every lane; fx, fy (L,) float, feared (L,) bool work arrays."""
    L = pos.shape[2]
    N = P.m + P.n
    for i in range(P.m):
        for l in range(L):
            out[i, 0, l] = _clip(cmd[i, 0, l], -1.0, 1.0) * P.vmax_shepherd
            out[i, 1, l] = _clip(cmd[i, 1, l], -1.0, 1.0) * P.vmax_shepherd
    for i in range(P.m, N):
        if P.sheep_occlusion == 1:
            for l in range(L):
                fx[l], fy[l] = kernels.sheep_force(i, pos[:, :, l], P)
        else:
            _sheep_force_lanes(i, pos, P, fx, fy, feared)
        for l in range(L):
            c = cs[i, 0, l]
            s = cs[i, 1, l]
            Fx = fx[l]
            Fy = fy[l]
            f_fwd = c * Fx + s * Fy
            f_lat = -s * Fx + c * Fy
            lin = P.k1 * f_fwd * P.speed_unit + P.u
            ang = P.turn_sign * P.k2 * f_lat * P.speed_unit
            lin = P.sheep_min_speed if lin < P.sheep_min_speed else lin
            out[i, 0, l] = _clip(lin + ang, -P.vmax_sheep, P.vmax_sheep)
            out[i, 1, l] = _clip(lin - ang, -P.vmax_sheep, P.vmax_sheep)


@njit(cache=True, inline='always')
def _sheep_force_lanes(i, pos, P, fx, fy, feared):
    """kernels.sheep_force (without occlusion) in every lane: a skipped term leaves F as it is."""
    L = pos.shape[2]
    rng = P.range_shepherd
    ck = P.c_shepherd * P.force_unit * P.force_unit
    for l in range(L):
        fx[l] = 0.0
        fy[l] = 0.0
        feared[l] = False
    for k in range(P.m):
        for l in range(L):
            dx = pos[i, 0, l] - pos[k, 0, l]
            dy = pos[i, 1, l] - pos[k, 1, l]
            d2 = dx * dx + dy * dy
            near = not (dx > rng or dx < -rng or d2 > rng * rng)
            feared[l] = feared[l] or near
            use = near and not d2 < 1e-18
            mag = ck / (d2 * math.sqrt(d2))
            fx[l] = fx[l] + mag * dx if use else fx[l]
            fy[l] = fy[l] + mag * dy if use else fy[l]
    all_feared = P.fear_overrides == 1
    for l in range(L):
        all_feared = all_feared and feared[l]
    if all_feared:
        return
    rng = P.range_sheep
    ck = P.c_sheep * P.force_unit * P.force_unit
    override = P.fear_overrides == 1
    for k in range(P.m, P.m + P.n):
        if k == i:
            continue
        for l in range(L):
            dx = pos[i, 0, l] - pos[k, 0, l]
            dy = pos[i, 1, l] - pos[k, 1, l]
            d2 = dx * dx + dy * dy
            use = not (dx > rng or dx < -rng or d2 < 1e-18 or d2 > rng * rng
                       or (override and feared[l]))
            mag = ck / (d2 * math.sqrt(d2))
            fx[l] = fx[l] + mag * dx if use else fx[l]
            fy[l] = fy[l] + mag * dy if use else fy[l]


@njit(cache=True, error_model='numpy')
def noisy_wheels_lanes(nominal, skeys, counter, P, out):
    """kernels.noisy_wheels in every lane; skeys[l] = the lane's wheel stream key."""
    L = nominal.shape[2]
    a = P.wheel_noise
    base = np.uint64(counter) * np.uint64(1 << 22)
    for i in range(P.m + P.n):
        for l in range(L):
            if a == 0.0:
                out[i, 0, l] = nominal[i, 0, l]
                out[i, 1, l] = nominal[i, 1, l]
            else:
                zl, zr = uniform_pair(skeys[l], base + np.uint64(i))
                out[i, 0, l] = nominal[i, 0, l] * (1.0 + a * (2.0 * zl - 1.0))
                out[i, 1, l] = nominal[i, 1, l] * (1.0 + a * (2.0 * zr - 1.0))


@njit(cache=True, error_model='numpy')
def prepare_motion_lanes(wheels, cs, P, motion):
    """kernels.prepare_motion in every lane: motion (N, 5, L)."""
    L = wheels.shape[2]
    for i in range(P.m + P.n):
        for l in range(L):
            v = 0.5 * (wheels[i, 0, l] + wheels[i, 1, l])
            w = (wheels[i, 1, l] - wheels[i, 0, l]) / P.axle
            ch, sh = kernels._rotation(0.5 * w * P.dt)
            c = cs[i, 0, l]
            sn = cs[i, 1, l]
            if P.midpoint == 1.0:
                hx = c * ch - sn * sh
                hy = sn * ch + c * sh
            else:
                hx = c
                hy = sn
            motion[i, 0, l] = v * P.dt * hx
            motion[i, 1, l] = v * P.dt * hy
            motion[i, 2, l] = ch * ch - sh * sh
            motion[i, 3, l] = 2.0 * ch * sh
            motion[i, 4, l] = w * P.dt


@njit(cache=True, error_model='numpy')
def integrate_lanes(pos, theta, cs, motion, P):
    """kernels.integrate (move, then turn heading and displacement) in every lane."""
    L = pos.shape[2]
    for i in range(P.m + P.n):
        for l in range(L):
            dx = motion[i, 0, l]
            dy = motion[i, 1, l]
            pos[i, 0, l] += dx
            pos[i, 1, l] += dy
            cf = motion[i, 2, l]
            sf = motion[i, 3, l]
            motion[i, 0, l] = dx * cf - dy * sf
            motion[i, 1, l] = dy * cf + dx * sf
            c = cs[i, 0, l]
            sn = cs[i, 1, l]
            cs[i, 0, l] = c * cf - sn * sf
            cs[i, 1, l] = sn * cf + c * sf
            theta[i, l] += motion[i, 4, l]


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
        for l in range(L):
            active[l] = 1
            kmax = max(kmax, npairs[l])
        for _ in range(P.collision_iterations):
            for q in range(kmax):
                for l in range(L):
                    if q >= npairs[l] or not active[l] & 1:
                        continue
                    i = pairs[l, q, 0]
                    j = pairs[l, q, 1]
                    dx = pos[j, 0, l] - pos[i, 0, l]
                    dy = pos[j, 1, l] - pos[i, 1, l]
                    d = math.sqrt(dx * dx + dy * dy)
                    if d < 1e-12:
                        dx, dy, d = 1.0, 0.0, 1.0
                    push = max(0.5 * (dmin - d) / d, 0.0)
                    pos[i, 0, l] -= push * dx
                    pos[i, 1, l] -= push * dy
                    pos[j, 0, l] += push * dx
                    pos[j, 1, l] += push * dy
                    if push > 0.0:
                        active[l] |= 2
            more = False
            for l in range(L):
                active[l] = 1 if active[l] & 2 else 0    # another pass only where one moved
                more = more or active[l] == 1
            if not more:
                break
    if P.goal_solid == 1:
        gmin = P.r + P.goal_radius
        for i in range(N):
            for l in range(L):
                dx = pos[i, 0, l] - gx
                dy = pos[i, 1, l] - gy
                d2 = dx * dx + dy * dy
                if d2 < gmin * gmin:
                    d = math.sqrt(d2)
                    if d < 1e-12:
                        dx, dy, d = 1.0, 0.0, 1.0
                    pos[i, 0, l] = gx + dx / d * gmin
                    pos[i, 1, l] = gy + dy / d * gmin


@njit(cache=True, error_model='numpy')
def flock_cost_lanes(pos, gx, gy, P, cx, cy, out):
    """kernels.flock_cost in every lane: out (L,); cx, cy (L,) work arrays."""
    L = pos.shape[2]
    n = P.n
    for l in range(L):
        cx[l] = 0.0
        cy[l] = 0.0
    for i in range(P.m, P.m + n):
        for l in range(L):
            cx[l] += pos[i, 0, l]
            cy[l] += pos[i, 1, l]
    for l in range(L):
        cx[l] /= n
        cy[l] /= n
        out[l] = 0.0
    for i in range(P.m, P.m + n):
        for l in range(L):
            out[l] += (cx[l] - pos[i, 0, l]) ** 2 + (cy[l] - pos[i, 1, l]) ** 2
    for l in range(L):
        goal2 = (cx[l] - gx) ** 2 + (cy[l] - gy) ** 2
        out[l] = out[l] * goal2 / (4.0 * n * P.r * P.r) * P.fitness_scale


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
    for l in range(L):
        order[l] = np.arange(N)
    z = np.zeros
    return LaneScratch(z((N, 2, L)), z((N, 2, L)), z((N, 2, L)), z((N, 5, L)),
                       z((L, C, 2), np.int64), z(L, np.int64), order, z((L, C, 2), np.int64),
                       z((L, N + 1), np.int64), z((L, C, 2), np.int64), z((L, C), np.int64),
                       z((L, N), np.int64), z((L, 2 * N + 2), np.int64), z((L, 1), np.int64),
                       z((L, 1, 3)), z(L, np.int64), z(L), z(L), z(L, np.bool_), z(L),
                       z(L, np.int64), z(L))


@njit(cache=True, error_model='numpy')
def _lane_candidates(pos, P, S):
    """kernels.contact_candidates in every lane: S.pairs[l, :S.npairs[l]].

    Up to SWEEP_MIN_AGENTS robots every pair is tested in all lanes at once and appended to
    the lists of the lanes where it is close, which keeps each lane's (i, j) order.
    """
    L = pos.shape[2]
    N = P.m + P.n
    if N > kernels.SWEEP_MIN_AGENTS:
        for l in range(L):
            W = ContactWork(S.order[l], S.found[l], S.first[l], S.cand[l], S.rounds[l],
                            S.next_free[l], S.per_round[l], S.nrounds[l], S.push[l])
            S.npairs[l] = kernels.contact_candidates(pos[:, :, l], P, S.pairs[l], W)
        return
    lim = 2.0 * P.r + P.contact_margin
    lim2 = lim * lim
    close = S.kind
    for l in range(L):
        S.npairs[l] = 0
    for i in range(N):
        for j in range(i + 1, N):
            some = 0
            for l in range(L):
                dx = pos[j, 0, l] - pos[i, 0, l]
                dy = pos[j, 1, l] - pos[i, 1, l]
                c = 0 if dx >= lim or dx <= -lim or not dx * dx + dy * dy < lim2 else 1
                close[l] = c
                some += c
            if some == 0:
                continue
            for l in range(L):
                if close[l] == 1:
                    k = S.npairs[l]
                    S.cand[l, k, 0] = i
                    S.cand[l, k, 1] = j
                    S.npairs[l] = k + 1
    for l in range(L):
        W = ContactWork(S.order[l], S.found[l], S.first[l], S.cand[l], S.rounds[l],
                        S.next_free[l], S.per_round[l], S.nrounds[l], S.push[l])
        kernels.resolution_order(S.cand[l], S.npairs[l], N, S.pairs[l], W)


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
    for l in range(L):
        lkeys[l] = keys[w0 + l]
        skeys[l] = stream_key(keys[w0 + l], STREAM_WHEEL)
        for i in range(N):
            pos[i, 0, l] = pos0[w0 + l, i, 0]
            pos[i, 1, l] = pos0[w0 + l, i, 1]
            theta[i, l] = theta0[w0 + l, i]
    S = make_lane_scratch(N, L)
    for i in range(N):
        for l in range(L):
            S.cs[i, 0, l] = math.cos(theta[i, l])
            S.cs[i, 1, l] = math.sin(theta[i, l])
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
            for l in range(L):
                r = readings[i, l]
                cmd[i, 0, l] = tables[w0 + l, r, 0]
                cmd[i, 1, l] = tables[w0 + l, r, 1]
                if record_counts:
                    counts[w0 + l, k, r] += 1
        advance_tick_lanes(pos, theta, cmd, skeys, k, P, S)
        for l in range(L):
            fitness[l] += (k + 1) * S.cost[l]
    if record_frames and P.ticks % frame_every == 0:
        _frame(pos, theta, w0, P.ticks // frame_every, frames)
    gx, gy = goal_at(P.ticks * P.period, P)
    for l in range(L):
        w = w0 + l
        out[w, 0] = fitness[l]
        out[w, 1] = kernels.sheep_in_goal(pos[:, :, l], gx, gy, P)
        for i in range(N):
            out[w, 2 + 3 * i] = pos[i, 0, l]
            out[w, 3 + 3 * i] = pos[i, 1, l]
            out[w, 4 + 3 * i] = theta[i, l]


@njit(cache=True)
def _frame(pos, theta, w0, f, frames):
    for l in range(pos.shape[2]):
        for i in range(pos.shape[0]):
            frames[w0 + l, f, i, 0] = pos[i, 0, l]
            frames[w0 + l, f, i, 1] = pos[i, 1, l]
            frames[w0 + l, f, i, 2] = theta[i, l]


@njit(parallel=True, cache=True)
def run_batch(pos0, theta0, keys, tables, P, counts, frame_every, frames, out, lanes):
    """kernels.run_batch with worlds in groups of `lanes` (the last group may be smaller)."""
    W = pos0.shape[0]
    groups = (W + lanes - 1) // lanes
    for g in prange(groups):
        w0 = g * lanes
        _run_group(w0, min(lanes, W - w0), pos0, theta0, keys, tables, P, counts, frame_every,
                   frames, out)
