"""Numba kernels shared by every engine: sensor, sheep, noise, kinematics, contacts, cost.

All model parameters arrive in a `KernelParams` tuple, never as module globals, because
numba freezes globals into its cached machine code. Agent arrays hold the m shepherds first,
then the n sheep: pos (N, 2) in m, theta (N,) in rad.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit, prange
import numpy as np

from . import paper

# Random streams of the counter-based generator (docs/MODEL.md, Determinism).
STREAM_WHEEL = np.uint64(1)
STREAM_SENSOR = np.uint64(2)

GOAL_STATIC, GOAL_LINE, GOAL_CIRCLE = 0, 1, 2
GOAL_MOTIONS = {'static': GOAL_STATIC, 'line': GOAL_LINE, 'circle': GOAL_CIRCLE}
SWEEP_MIN_AGENTS = 48     # contact candidates by sweep and prune above this many robots
# Version of the trials' digits: bump it with every change that alters any trial's result (the
# floating-point arithmetic, the contact order, a random stream). Cached sweep cells carry it.
ENGINE_VERSION = 2


class KernelParams(NamedTuple):
    m: int
    n: int
    states: int
    ticks: int
    substeps: int
    dt: float
    r: float
    axle: float
    vmax_shepherd: float
    vmax_sheep: float
    wheel_noise: float
    noise_per_step: int
    collisions: int
    collision_iterations: int
    goal_solid: int
    half_angle: float
    origin_offset: float
    depth_surface: int
    turn_sign: float
    force_unit: float
    speed_unit: float
    k1: float
    k2: float
    u: float
    c_shepherd: float
    c_sheep: float
    range_shepherd: float
    range_sheep: float
    sheep_min_speed: float
    goal_radius: float
    goal_region: float
    p_sheep: float
    p_shepherd: float
    p_goal: float
    goal_motion: int
    goal_x0: float
    goal_y0: float
    goal_speed: float
    goal_heading: float
    goal_path_radius: float
    period: float
    fitness_scale: float
    midpoint: float
    fear_overrides: int
    contact_margin: float
    sheep_occlusion: int
    tan_half_angle: float


def contact_margin(w) -> float:
    """Twice the farthest a robot can travel in one control tick, plus half a radius for pushes."""
    vmax = max(w.shepherd_max_speed, w.sheep_max_speed) * (1.0 + w.wheel_noise)
    return 2.0 * vmax * w.control_period + 0.5 * w.robot_radius


def kernel_params(scn) -> KernelParams:
    """Flatten a ScenarioConfig into the tuple the kernels take."""
    w = scn.world
    p = scn.sensor_noise
    on = scn.sensor_noise_on
    return KernelParams(
        m=int(scn.n_shepherds), n=int(scn.n_sheep), states=int(scn.sensor_states),
        ticks=int(scn.ticks), substeps=int(w.substeps), dt=float(w.dt), r=float(w.robot_radius),
        axle=float(w.axle), vmax_shepherd=float(w.shepherd_max_speed),
        vmax_sheep=float(w.sheep_max_speed), wheel_noise=float(w.wheel_noise),
        noise_per_step=int(w.wheel_noise_model == 'per_step'),
        collisions=int(w.collisions == 'enki'), collision_iterations=int(w.collision_iterations),
        goal_solid=int(w.goal_solid), half_angle=float(w.sensor_half_angle),
        origin_offset=float(w.robot_radius if w.sensor_origin == 'front' else 0.0),
        depth_surface=int(w.sensor_depth == 'surface'), turn_sign=float(w.sheep_turn_sign),
        force_unit=float(w.sheep_force_unit), speed_unit=float(paper.FORCE_SPEED_UNIT),
        k1=float(w.sheep_k1), k2=float(w.sheep_k2), u=float(w.sheep_u),
        c_shepherd=float(w.c_shepherd), c_sheep=float(w.c_sheep),
        range_shepherd=float(w.sheep_shepherd_range), range_sheep=float(w.sheep_sheep_range),
        sheep_min_speed=float(w.sheep_min_speed),
        goal_radius=float(scn.goal_radius), goal_region=float(scn.goal_region_radius),
        p_sheep=float(p if on in ('all', 'sheep') else 0.0),
        p_shepherd=float(p if on in ('all', 'shepherd') else 0.0),
        p_goal=float(p if on in ('all', 'goal') else 0.0),
        goal_motion=GOAL_MOTIONS[scn.goal_motion], goal_x0=float(scn.goal_x),
        goal_y0=float(scn.goal_y), goal_speed=float(scn.goal_speed),
        goal_heading=float(scn.goal_heading), goal_path_radius=float(scn.goal_path_radius),
        period=float(w.control_period),
        fitness_scale=float(1.0 / paper.FITNESS_LENGTH_UNIT ** 2),
        midpoint=float(w.integrator == 'midpoint'),
        fear_overrides=int(w.sheep_fear_overrides),
        contact_margin=float(contact_margin(w)),
        sheep_occlusion=int(w.sheep_occlusion),
        tan_half_angle=float(math.tan(w.sensor_half_angle)))


# --- counter-based random numbers -------------------------------------------------------

@njit(cache=True, inline='always')
def splitmix64(z):
    z = np.uint64(z) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline='always')
def stream_key(key, stream):
    """Key of one random stream of a trial."""
    return splitmix64(np.uint64(key) ^ (np.uint64(stream) << np.uint64(56)))


@njit(cache=True, inline='always')
def random_bits(skey, counter):
    """Return 64 random bits as a pure function of (stream key, counter).

    The bits are SplitMix64's counter-th output.
    """
    return splitmix64(np.uint64(skey) + np.uint64(counter) * np.uint64(0x9E3779B97F4A7C15))


@njit(cache=True, inline='always')
def uniform01(skey, counter):
    """U[0, 1) with 53 bits."""
    return float(random_bits(skey, counter) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline='always')
def uniform_pair(skey, counter):
    """Two U[0, 1) with 32 bits each, from one draw."""
    z = random_bits(skey, counter)
    return (float(z >> np.uint64(32)) * (1.0 / 4294967296.0),
            float(z & np.uint64(0xFFFFFFFF)) * (1.0 / 4294967296.0))


# --- goal path ------------------------------------------------------------------------

@njit(cache=True, inline='always')
def goal_at(t, P):
    """Goal centre at time t (s)."""
    if P.goal_motion == GOAL_LINE:
        s = P.goal_speed * t
        return P.goal_x0 + s * math.cos(P.goal_heading), P.goal_y0 + s * math.sin(P.goal_heading)
    if P.goal_motion == GOAL_CIRCLE:
        a = P.goal_speed * t / P.goal_path_radius
        cx = P.goal_x0 - P.goal_path_radius
        return cx + P.goal_path_radius * math.cos(a), P.goal_y0 + P.goal_path_radius * math.sin(a)
    return P.goal_x0, P.goal_y0


# --- line-of-sight sensor (Eqs. 1 and 8) -------------------------------------------------

@njit(cache=True, inline='always')
def _sight(ox, oy, c, s, px, py, rho, P):
    """Depth at which a disc (px, py, rho) is seen from origin o along (c, s); inf if not."""
    return sight_in_cone(ox, oy, c, s, px, py, rho, P.half_angle, P.tan_half_angle,
                         P.depth_surface)


@njit(cache=True, inline='always')
def sight_in_cone(ox, oy, c, s, px, py, rho, half, tan_half, surface):
    """Depth at which disc (px, py, rho) is seen in the cone (c, s) +- half; inf if not.

    A ray (half 0) hits the disc; a cone sees it when the disc's angular span
    +-atan(rho / dist) (Enki's CircularCam) overlaps +-half around the heading
    (tan_half = tan(half); surface 1: depth to the disc's surface, else to its centre).
    """
    wx = px - ox
    wy = py - oy
    along = wx * c + wy * s
    perp = abs(wx * s - wy * c)
    d2 = wx * wx + wy * wy
    if d2 <= rho * rho:
        return 0.0
    if half == 0.0:
        if along <= 0.0 or perp > rho:
            return math.inf
    else:
        t = tan_half
        if along <= 0.0 and t <= 1.0:
            return math.inf          # dist > rho >= rho t: the span ends short of 90 degrees
        dist = math.sqrt(d2)
        if dist > rho * t:
            # atan(rho / dist) + half_angle < pi / 2: compare tangents, no trigonometry
            if along <= 0.0 or perp * (dist - rho * t) > along * (rho + t * dist):
                return math.inf
        elif math.atan2(perp, along) > math.atan(rho / dist) + half:
            return math.inf
    if surface == 1:
        if perp < rho and along > 0.0:
            return along - math.sqrt(rho * rho - perp * perp)
        return math.sqrt(d2) - rho
    return math.sqrt(d2)


@njit(cache=True, inline='always')
def sense(i, pos, cs, gx, gy, key, tick, P):
    """Return the reading I of shepherd i, false-negative noise included.

    cs[i] holds (cos, sin) of its heading.
    """
    N = P.m + P.n
    c = cs[i, 0]
    s = cs[i, 1]
    ox = pos[i, 0] + P.origin_offset * c
    oy = pos[i, 1] + P.origin_offset * s
    best = math.inf
    kind = 0
    for j in range(N):
        if j == i:
            continue
        d = _sight(ox, oy, c, s, pos[j, 0], pos[j, 1], P.r, P)
        if d < best:
            best = d
            kind = paper.SHEPHERD if j < P.m else paper.SHEEP
    dg = _sight(ox, oy, c, s, gx, gy, P.goal_radius, P)
    return reading_of(kind, best, dg, i, key, tick, P)


@njit(cache=True, inline='always')
def reading_of(kind, best, dg, i, key, tick, P):
    """Return shepherd i's reading I from the nearest agent (kind, depth best) and the goal's.

    Eq. 1 or Eq. 8 with false-negative noise; the last step of `sense`.
    """
    skey = stream_key(key, STREAM_SENSOR)
    base = np.uint64(tick) * np.uint64(1 << 22) + np.uint64(i) * np.uint64(2)
    if P.states == 4:
        if dg < best:
            kind = paper.GOAL
        if kind == paper.NOTHING:
            return kind
        p = P.p_goal if kind == paper.GOAL else (
            P.p_sheep if kind == paper.SHEEP else P.p_shepherd)
        if p > 0.0 and uniform01(skey, base) < p:
            return paper.NOTHING
        return kind
    goal_seen = dg < math.inf
    if kind != paper.NOTHING and not best < dg:
        kind = paper.NOTHING              # an agent behind the goal is hidden (Eq. 8)
    if kind != paper.NOTHING:
        p = P.p_sheep if kind == paper.SHEEP else P.p_shepherd
        if p > 0.0 and uniform01(skey, base) < p:
            kind = paper.NOTHING
    if goal_seen and P.p_goal > 0.0:
        if uniform01(skey, base + np.uint64(1)) < P.p_goal:
            goal_seen = False
    if goal_seen:
        return paper.GOAL if kind == paper.NOTHING else kind + 3
    return kind


@njit(cache=True, inline='always')
def sense_all(pos, cs, tick, key, P, out):
    gx, gy = goal_at(tick * P.period, P)
    for i in range(P.m):
        out[i] = sense(i, pos, cs, gx, gy, key, tick, P)


# --- wheel commands -----------------------------------------------------------------------

@njit(cache=True, inline='always')
def _clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@njit(cache=True)
def _occluded(i, k, pos, d2, P):
    """Return True if another robot's disc blocks the line from agent i to the centre of k."""
    ex = pos[k, 0] - pos[i, 0]
    ey = pos[k, 1] - pos[i, 1]
    for j in range(P.m + P.n):
        if j == i or j == k:
            continue
        wx = pos[j, 0] - pos[i, 0]
        wy = pos[j, 1] - pos[i, 1]
        t = wx * ex + wy * ey
        if t <= 0.0 or t >= d2:
            continue
        cross = wx * ey - wy * ex
        if cross * cross < P.r * P.r * d2:
            return True
    return False


@njit(cache=True, inline='always')
def sheep_force(i, pos, P):
    """Repulsion F_i on agent i (Eq. 3), world frame, in force units.

    Agent k repels within its range with c_k / |x_i - x_k|^2 along the unit vector from k to
    i, distances in force units. With fear_overrides, a shepherd within range_shepherd makes
    sheep i ignore the other sheep. The two loops stay written out: a shared inline helper
    returning (fx, fy, in_range) made a control tick 35 % slower (9.1 vs 6.8 us, measured).
    """
    fx = 0.0
    fy = 0.0
    rng = P.range_shepherd
    ck = P.c_shepherd * P.force_unit * P.force_unit
    feared = False
    for k in range(P.m):
        if k == i:
            continue
        dx = pos[i, 0] - pos[k, 0]
        if dx > rng or dx < -rng:
            continue
        dy = pos[i, 1] - pos[k, 1]
        d2 = dx * dx + dy * dy
        if d2 > rng * rng:
            continue
        feared = True
        if d2 < 1e-18 or (P.sheep_occlusion == 1 and _occluded(i, k, pos, d2, P)):
            continue
        mag = ck / (d2 * math.sqrt(d2))
        fx += mag * dx
        fy += mag * dy
    if feared and P.fear_overrides == 1:
        return fx, fy
    rng = P.range_sheep
    ck = P.c_sheep * P.force_unit * P.force_unit
    for k in range(P.m, P.m + P.n):
        if k == i:
            continue
        dx = pos[i, 0] - pos[k, 0]
        if dx > rng or dx < -rng:
            continue
        dy = pos[i, 1] - pos[k, 1]
        d2 = dx * dx + dy * dy
        if d2 < 1e-18 or d2 > rng * rng:
            continue
        if P.sheep_occlusion == 1 and _occluded(i, k, pos, d2, P):
            continue
        mag = ck / (d2 * math.sqrt(d2))
        fx += mag * dx
        fy += mag * dy
    return fx, fy


@njit(cache=True, inline='always')
def wheel_commands(pos, cs, cmd, P, out):
    """Nominal wheel speeds (m/s): shepherds from normalised cmd (Eq. 2), sheep from Eq. 4.

    cs holds (cos, sin) of every heading (see `headings`).
    """
    for i in range(P.m):
        out[i, 0] = _clip(cmd[i, 0], -1.0, 1.0) * P.vmax_shepherd
        out[i, 1] = _clip(cmd[i, 1], -1.0, 1.0) * P.vmax_shepherd
    for i in range(P.m, P.m + P.n):
        Fx, Fy = sheep_force(i, pos, P)
        c = cs[i, 0]
        s = cs[i, 1]
        fx = c * Fx + s * Fy           # forward component, local frame
        fy = -s * Fx + c * Fy          # lateral component, to the left
        lin = P.k1 * fx * P.speed_unit + P.u
        ang = P.turn_sign * P.k2 * fy * P.speed_unit
        if lin < P.sheep_min_speed:
            lin = P.sheep_min_speed
        out[i, 0] = _clip(lin + ang, -P.vmax_sheep, P.vmax_sheep)   # Eq. 4, left
        out[i, 1] = _clip(lin - ang, -P.vmax_sheep, P.vmax_sheep)   # Eq. 4, right


@njit(cache=True, inline='always')
def noisy_wheels(nominal, key, counter, P, out):
    """Each wheel speed times (1 + U(-a, a)), a = wheel_noise (footnote 1)."""
    N = P.m + P.n
    a = P.wheel_noise
    if a == 0.0:
        out[:N] = nominal[:N]
        return
    skey = stream_key(key, STREAM_WHEEL)
    base = np.uint64(counter) * np.uint64(1 << 22)
    for i in range(N):
        zl, zr = uniform_pair(skey, base + np.uint64(i))
        out[i, 0] = nominal[i, 0] * (1.0 + a * (2.0 * zl - 1.0))
        out[i, 1] = nominal[i, 1] * (1.0 + a * (2.0 * zr - 1.0))


# --- kinematics and contacts -------------------------------------------------------------

@njit(cache=True, inline='always')
def _rotation(x):
    """(cos x, sin x); Taylor series to x^8 for the small angles of one physics step."""
    if abs(x) > 0.1:
        return math.cos(x), math.sin(x)
    x2 = x * x
    c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0))))
    sn = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0))))
    return c, sn


@njit(cache=True, inline='always')
def headings(theta, P, cs):
    """cs[i] = (cos theta_i, sin theta_i), at the start of a trial; `turn` keeps it current."""
    for i in range(P.m + P.n):
        cs[i, 0] = math.cos(theta[i])
        cs[i, 1] = math.sin(theta[i])


@njit(cache=True, inline='always')
def prepare_motion(wheels, cs, P, motion):
    """Per robot, for wheel speeds held from now on: displacement, rotation and omega dt.

    motion[i] = the next physics step's displacement (dx, dy), the rotation (cos, sin) of
    omega dt, and omega dt.

    Enki moves a robot along its mid-step heading theta + omega dt / 2 (midpoint) or its
    start-of-step heading (euler); each later step's displacement is the last one turned
    by omega dt.
    """
    for i in range(P.m + P.n):
        v = 0.5 * (wheels[i, 0] + wheels[i, 1])
        w = (wheels[i, 1] - wheels[i, 0]) / P.axle
        ch, sh = _rotation(0.5 * w * P.dt)
        c = cs[i, 0]
        sn = cs[i, 1]
        if P.midpoint == 1.0:
            hx = c * ch - sn * sh
            hy = sn * ch + c * sh
        else:
            hx = c
            hy = sn
        motion[i, 0] = v * P.dt * hx
        motion[i, 1] = v * P.dt * hy
        motion[i, 2] = ch * ch - sh * sh
        motion[i, 3] = 2.0 * ch * sh
        motion[i, 4] = w * P.dt


@njit(cache=True, inline='always')
def turn(theta, cs, motion, P):
    """After one physics step: turn heading, (cos, sin) and displacement by omega dt."""
    for i in range(P.m + P.n):
        cf = motion[i, 2]
        sf = motion[i, 3]
        dx = motion[i, 0]
        dy = motion[i, 1]
        motion[i, 0] = dx * cf - dy * sf
        motion[i, 1] = dy * cf + dx * sf
        c = cs[i, 0]
        sn = cs[i, 1]
        cs[i, 0] = c * cf - sn * sf
        cs[i, 1] = sn * cf + c * sf
        theta[i] += motion[i, 4]


@njit(cache=True, inline='always')
def integrate(pos, theta, cs, motion, P):
    """One physics step of differential drive, wheel speeds held over dt."""
    for i in range(P.m + P.n):
        pos[i, 0] += motion[i, 0]
        pos[i, 1] += motion[i, 1]
    turn(theta, cs, motion, P)


@njit(cache=True, inline='always')
def step_velocities(motion, P, vel):
    """Velocities (vx, vy, omega) that cover the next physics step's motion in dt."""
    for i in range(P.m + P.n):
        vel[i, 0] = motion[i, 0] / P.dt
        vel[i, 1] = motion[i, 1] / P.dt
        vel[i, 2] = motion[i, 4] / P.dt


@njit(cache=True)
def _sweep_candidates(pos, N, lim, lim2, W):
    """`contact_candidates` by sweep and prune along x, for many robots; returns the count."""
    cand = W.cand
    found = W.found
    first = W.first
    order = W.order
    # sweep and prune along x: insertion sort of last tick's order (nearly sorted, O(N)),
    # then each robot is tested only against those ahead of it within lim in x
    for a in range(1, N):
        o = order[a]
        x = pos[o, 0]
        b = a - 1
        while b >= 0 and pos[order[b], 0] > x:
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = o
    for i in range(N + 1):
        first[i] = 0
    k = 0
    for a in range(N):
        i = order[a]
        xi = pos[i, 0]
        yi = pos[i, 1]
        for b in range(a + 1, N):
            j = order[b]
            dx = pos[j, 0] - xi
            if dx >= lim:
                break
            dy = pos[j, 1] - yi
            if dx * dx + dy * dy < lim2:
                lo = min(i, j)
                found[k, 0] = lo
                found[k, 1] = max(i, j)
                first[lo + 1] += 1
                k += 1
    # into (i, j) order, whatever the sweep's order: counting sort by i, insertion by j
    for i in range(N):
        first[i + 1] += first[i]
    for q in range(k):
        lo = found[q, 0]
        o = first[lo]
        cand[o, 0] = lo
        cand[o, 1] = found[q, 1]
        first[lo] = o + 1
    start = 0
    for i in range(N):
        end = first[i]
        for a in range(start + 1, end):
            hi = cand[a, 1]
            b = a - 1
            while b >= start and cand[b, 1] > hi:
                cand[b + 1, 1] = cand[b, 1]
                b -= 1
            cand[b + 1, 1] = hi
        start = end
    return k


@njit(cache=True, inline='always')
def contact_candidates(pos, P, pairs, W):
    """Pairs (i < j) that could touch within one control tick, in resolution order; count.

    Within a tick no robot moves more than CONTACT_MARGIN / 2 relative to the start, so
    resolving only these pairs gives the same result as testing all pairs. Found by testing
    all pairs, or above SWEEP_MIN_AGENTS robots by sweep and prune, into the same (i, j)
    order. Resolution order: pairs grouped into rounds in which no robot appears twice (greedy
    edge colouring of the (i, j) list), so consecutive resolutions rarely wait on each other.
    W holds the work arrays.
    """
    N = P.m + P.n
    lim = 2.0 * P.r + P.contact_margin
    lim2 = lim * lim
    cand = W.cand
    k = 0
    if N <= SWEEP_MIN_AGENTS:
        for i in range(N):
            xi = pos[i, 0]
            yi = pos[i, 1]
            for j in range(i + 1, N):
                dx = pos[j, 0] - xi
                if dx >= lim or dx <= -lim:
                    continue
                dy = pos[j, 1] - yi
                if dx * dx + dy * dy < lim2:
                    cand[k, 0] = i
                    cand[k, 1] = j
                    k += 1
    else:
        k = _sweep_candidates(pos, N, lim, lim2, W)
    resolution_order(W.cand, k, N, pairs, W)
    return k


@njit(cache=True, inline='always')
def resolution_order(cand, k, N, pairs, W):
    """pairs[:k] = the k candidates cand[:k] ((i, j) order) grouped into rounds (greedy).

    Round of a pair: the first in which neither robot has a pair yet; W.nrounds[0] = rounds.
    """
    rnd = W.rounds
    next_free = W.next_free
    per_round = W.per_round
    for i in range(N):
        next_free[i] = 0
    nrounds = 0
    for q in range(k):
        i = cand[q, 0]
        j = cand[q, 1]
        r = max(next_free[i], next_free[j])
        rnd[q] = r
        next_free[i] = r + 1
        next_free[j] = r + 1
        if r + 1 > nrounds:
            nrounds = r + 1
    for r in range(nrounds + 1):
        per_round[r] = 0
    for q in range(k):
        per_round[rnd[q] + 1] += 1
    for r in range(nrounds):
        per_round[r + 1] += per_round[r]        # start offset of each round
    for q in range(k):
        r = rnd[q]
        o = per_round[r]
        pairs[o, 0] = cand[q, 0]
        pairs[o, 1] = cand[q, 1]
        per_round[r] = o + 1                     # ends as the end offset of round r
    W.nrounds[0] = nrounds


@njit(cache=True, inline='always')
def collide(pos, gx, gy, P, pairs, npairs, W):
    """Enki-style contacts: overlaps removed by position, shared equally (equal masses).

    Pairs are resolved one after another in the order of `contact_candidates`.
    """
    N = P.m + P.n
    dmin = 2.0 * P.r
    if P.collisions == 1:
        for _ in range(P.collision_iterations):
            moved = False
            for k in range(npairs):
                i = pairs[k, 0]
                j = pairs[k, 1]
                dx = pos[j, 0] - pos[i, 0]
                dy = pos[j, 1] - pos[i, 1]
                d = math.sqrt(dx * dx + dy * dy)
                if d < 1e-12:
                    dx, dy, d = 1.0, 0.0, 1.0
                # branch-free: resting contacts sit at d = dmin to rounding, where a branch
                # on d < dmin is unpredictable; a zero push leaves positions bit-unchanged
                push = max(0.5 * (dmin - d) / d, 0.0)
                pos[i, 0] -= push * dx
                pos[i, 1] -= push * dy
                pos[j, 0] += push * dx
                pos[j, 1] += push * dy
                moved |= push > 0.0
            if not moved:
                break
    if P.goal_solid == 1:
        gmin = P.r + P.goal_radius
        for i in range(N):
            dx = pos[i, 0] - gx
            dy = pos[i, 1] - gy
            d2 = dx * dx + dy * dy
            if d2 < gmin * gmin:
                d = math.sqrt(d2)
                if d < 1e-12:
                    dx, dy, d = 1.0, 0.0, 1.0
                pos[i, 0] = gx + dx / d * gmin
                pos[i, 1] = gy + dy / d * gmin


# --- metrics ------------------------------------------------------------------------------

@njit(cache=True, inline='always')
def flock_cost(pos, gx, gy, P):
    """f(t) of Eq. 7, lengths in the paper's cm."""
    n = P.n
    cx = 0.0
    cy = 0.0
    for i in range(P.m, P.m + n):
        cx += pos[i, 0]
        cy += pos[i, 1]
    cx /= n
    cy /= n
    spread = 0.0
    for i in range(P.m, P.m + n):
        spread += (cx - pos[i, 0]) ** 2 + (cy - pos[i, 1]) ** 2
    goal2 = (cx - gx) ** 2 + (cy - gy) ** 2
    return spread * goal2 / (4.0 * n * P.r * P.r) * P.fitness_scale


@njit(cache=True)
def sheep_in_goal(pos, gx, gy, P):
    count = 0
    for i in range(P.m, P.m + P.n):
        if (pos[i, 0] - gx) ** 2 + (pos[i, 1] - gy) ** 2 <= P.goal_region ** 2:
            count += 1
    return count


# --- one control tick ----------------------------------------------------------------------

class Scratch(NamedTuple):
    """Work arrays of one world, allocated once."""

    nominal: np.ndarray   # (N, 2) wheel speeds before noise, m/s
    wheels: np.ndarray    # (N, 2) wheel speeds after noise, m/s
    cs: np.ndarray        # (N, 2) cos, sin of the headings
    vel: np.ndarray       # (N, 3) vx, vy, omega of the current physics step (pymunk)
    motion: np.ndarray    # (N, 5) step displacement dx, dy, cos/sin of omega dt, omega dt
    pairs: np.ndarray     # (N (N - 1) / 2, 2) contact candidates in resolution order
    contact: 'ContactWork'


class ContactWork(NamedTuple):
    """Work arrays of `contact_candidates`."""

    order: np.ndarray      # (N,) robots sorted by x at the last tick
    found: np.ndarray      # (N (N - 1) / 2, 2) candidates (min, max) in sweep order
    first: np.ndarray      # (N + 1,) per robot i: offset of its pairs (i, j) in cand
    cand: np.ndarray       # (N (N - 1) / 2, 2) candidates in (i, j) order
    rounds: np.ndarray     # (N (N - 1) / 2,) round of each candidate
    next_free: np.ndarray  # (N,) first round in which robot i is free
    per_round: np.ndarray  # (2 N + 2,) counts, then end offsets, per round
    nrounds: np.ndarray    # (1,) number of rounds
    push: np.ndarray       # (N (N - 1) / 2, 3) dx, dy and push of each pair of a round


@njit(cache=True)
def make_scratch(N):
    C = max(N * (N - 1) // 2, 1)
    W = ContactWork(np.arange(N), np.zeros((C, 2), np.int64), np.zeros(N + 1, np.int64),
                    np.zeros((C, 2), np.int64), np.zeros(C, np.int64), np.zeros(N, np.int64),
                    np.zeros(2 * N + 2, np.int64), np.zeros(1, np.int64),
                    np.zeros((C, 3)))
    return Scratch(np.zeros((N, 2)), np.zeros((N, 2)), np.zeros((N, 2)), np.zeros((N, 3)),
                   np.zeros((N, 5)), np.zeros((C, 2), np.int64), W)


@njit(cache=True)
def advance_tick(pos, theta, cmd, key, tick, P, S):
    """Apply cmd for control tick `tick`, run the physics substeps, return f(tick + 1).

    S.cs must hold the headings' (cos, sin) (`headings` at the start of a trial).
    """
    wheel_commands(pos, S.cs, cmd, P, S.nominal)
    npairs = contact_candidates(pos, P, S.pairs, S.contact) if P.collisions == 1 else 0
    if P.noise_per_step == 0:
        noisy_wheels(S.nominal, key, tick, P, S.wheels)
        prepare_motion(S.wheels, S.cs, P, S.motion)
    for sub in range(P.substeps):
        if P.noise_per_step == 1:
            noisy_wheels(S.nominal, key, tick * P.substeps + sub, P, S.wheels)
            prepare_motion(S.wheels, S.cs, P, S.motion)
        integrate(pos, theta, S.cs, S.motion, P)
        gx, gy = goal_at(tick * P.period + (sub + 1) * P.dt, P)
        collide(pos, gx, gy, P, S.pairs, npairs, S.contact)
    gx, gy = goal_at((tick + 1) * P.period, P)
    return flock_cost(pos, gx, gy, P)


@njit(cache=True)
def _run_one(w, pos0, theta0, keys, tables, P, counts, frame_every, frames, out):
    N = P.m + P.n
    pos = pos0[w].copy()
    theta = theta0[w].copy()
    readings = np.zeros(P.m, np.int64)
    cmd = np.zeros((P.m, 2))
    S = make_scratch(N)
    headings(theta, P, S.cs)
    key = keys[w]
    record_counts = counts.shape[0] > 0
    record_frames = frames.shape[0] > 0
    fitness = 0.0
    for k in range(P.ticks):
        if record_frames and k % frame_every == 0:
            f = k // frame_every
            for i in range(N):
                frames[w, f, i, 0] = pos[i, 0]
                frames[w, f, i, 1] = pos[i, 1]
                frames[w, f, i, 2] = theta[i]
        sense_all(pos, S.cs, k, key, P, readings)
        for i in range(P.m):
            cmd[i, 0] = tables[w, readings[i], 0]
            cmd[i, 1] = tables[w, readings[i], 1]
            if record_counts:
                counts[w, k, readings[i]] += 1
        fitness += (k + 1) * advance_tick(pos, theta, cmd, key, k, P, S)
    if record_frames and P.ticks % frame_every == 0:
        f = P.ticks // frame_every
        for i in range(N):
            frames[w, f, i, 0] = pos[i, 0]
            frames[w, f, i, 1] = pos[i, 1]
            frames[w, f, i, 2] = theta[i]
    gx, gy = goal_at(P.ticks * P.period, P)
    out[w, 0] = fitness
    out[w, 1] = sheep_in_goal(pos, gx, gy, P)
    for i in range(N):
        out[w, 2 + 3 * i] = pos[i, 0]
        out[w, 3 + 3 * i] = pos[i, 1]
        out[w, 4 + 3 * i] = theta[i]


@njit(parallel=True, cache=True)
def run_batch(pos0, theta0, keys, tables, P, counts, frame_every, frames, out):
    """Run whole trials for every world w in parallel, world w with controller tables[w].

    Results go to `out` (W, 2 + 3N): F(T), sheep in the goal region, final x, y, theta.
    """
    for w in prange(pos0.shape[0]):
        _run_one(w, pos0, theta0, keys, tables, P, counts, frame_every, frames, out)
