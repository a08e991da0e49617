"""Per-frame traces of a trial: where the flock and the ring of shepherds are, and what is seen.

A trace keeps, for every frame of a trial (positions and headings every `frame_every`
ticks), the TRACE_COLUMNS below instead of the frame itself, so that the traced cells of a
sweep stay small (`TraceSweep`). Readings are recomputed from the frame as `kernels.sense`
makes them, without sensor noise: the engine steps the headings' (cos, sin) incrementally
and the trace takes them from the heading, so a reading on the edge of the cone can differ
from the engine's in rare ticks; the trace is a measurement, not the trial.

`trial_summary` reduces a trace to the numbers of one trial over its herding window: from
`settle` s (the cage has formed) until the flock's centroid first enters the goal region,
or the end of the trace.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from numba import njit
import numpy as np

from shepherd_sim import kernels, paper

from .sweep import Sweep

TRACE_VERSION = 1       # part of a traced sweep's name: a changed trace is a new cache folder
TRACE_COLUMNS = (
    'goal_distance',    # m, flock centroid to goal centre
    'ring_radius',      # m, mean distance of the shepherds from the flock centroid
    'spread',           # m, RMS distance of the sheep from their centroid
    'pointing',         # shepherds whose sensor cone holds the goal disc (occlusion ignored)
    'seeing',           # of those, shepherds whose reading shows the goal
    'in_goal',          # sheep within the goal region
)
GOAL_DISTANCE, RING_RADIUS, SPREAD, POINTING, SEEING, IN_GOAL = range(len(TRACE_COLUMNS))


@njit(cache=True)
def _trace(frames, P, frame_every, out):
    """out[w, f] = TRACE_COLUMNS of frame f of trial w; P without sensor noise."""
    W, F, N = frames.shape[0], frames.shape[1], frames.shape[2]
    pos = np.empty((N, 2))
    cs = np.empty((N, 2))
    for w in range(W):
        for f in range(F):
            tick = min(f * frame_every, P.ticks)
            gx, gy = kernels.goal_at(tick * P.period, P)
            for i in range(N):
                pos[i, 0] = frames[w, f, i, 0]
                pos[i, 1] = frames[w, f, i, 1]
                cs[i, 0] = math.cos(frames[w, f, i, 2])
                cs[i, 1] = math.sin(frames[w, f, i, 2])
            cx = 0.0
            cy = 0.0
            for i in range(P.m, N):
                cx += pos[i, 0]
                cy += pos[i, 1]
            cx /= P.n
            cy /= P.n
            spread = 0.0
            for i in range(P.m, N):
                spread += (pos[i, 0] - cx) ** 2 + (pos[i, 1] - cy) ** 2
            ring = 0.0
            pointing = 0
            seeing = 0
            for i in range(P.m):
                ring += math.sqrt((pos[i, 0] - cx) ** 2 + (pos[i, 1] - cy) ** 2)
                c = cs[i, 0]
                s = cs[i, 1]
                dg = kernels._sight(pos[i, 0] + P.origin_offset * c,
                                    pos[i, 1] + P.origin_offset * s, c, s, gx, gy,
                                    P.goal_radius, P)
                if dg < math.inf:
                    pointing += 1
                    if kernels.sense(i, pos, cs, gx, gy, np.uint64(0), tick, P) >= paper.GOAL:
                        seeing += 1
            out[w, f, 0] = math.sqrt((cx - gx) ** 2 + (cy - gy) ** 2)
            out[w, f, 1] = ring / P.m
            out[w, f, 2] = math.sqrt(spread / P.n)
            out[w, f, 3] = pointing
            out[w, f, 4] = seeing
            out[w, f, 5] = kernels.sheep_in_goal(pos, gx, gy, P)


def traces(scn, frames, frame_every: int) -> np.ndarray:
    """(W, F, len(TRACE_COLUMNS)) float32 traces of frames (W, F, N, 3) of scenario scn."""
    P = kernels.kernel_params(scn)._replace(p_sheep=0.0, p_shepherd=0.0, p_goal=0.0)
    frames = np.ascontiguousarray(frames, dtype=np.float64)
    out = np.zeros(frames.shape[:2] + (len(TRACE_COLUMNS),))
    _trace(frames, P, int(frame_every), out)
    return out.astype(np.float32)


class TraceSweep(Sweep):
    """A Sweep whose traced cells keep traces (TRACE_COLUMNS per frame) instead of frames.

    A cell with frame_every > 0 stores and returns `CellResult.frames` as its traces.
    """

    def __init__(self, name: str, cache_dir, **kwargs):
        super().__init__(f'{name}_trace{TRACE_VERSION}', cache_dir, **kwargs)

    def save(self, cell, res) -> None:
        if cell.frame_every and res.frames is not None and res.frames.ndim == 4:
            res.frames = traces(cell.scenario, res.frames, cell.frame_every)
        super().save(cell, res)


def frame_times(scn, frame_every: int, frames: int) -> np.ndarray:
    """Time (s) of each of `frames` frames taken every `frame_every` ticks."""
    return np.minimum(np.arange(frames) * frame_every, scn.ticks) * scn.world.control_period


def frame_at(times: np.ndarray, t: float) -> int:
    """Index of the frame at time t (s); t must be a frame time."""
    f = int(np.argmin(np.abs(times - t)))
    if abs(times[f] - t) > 1e-6:
        raise ValueError(f'no frame at t = {t} s')
    return f


@dataclass(frozen=True)
class TrialSummary:
    """One trial's herding window [start_s, end_s] and what happened in it (nan: no window)."""

    start_s: float
    end_s: float
    arrived: bool            # the centroid entered the goal region within the trace
    ring_radius: float       # m, mean over the window
    spread: float            # m, mean over the window
    drift: float             # m/s, (goal distance at start - at end) / (end - start)
    pointing: int            # shepherd-frames pointing at the goal in the window
    seeing: int              # of those, shepherd-frames reading the goal


def trial_summary(trace: np.ndarray, times: np.ndarray, start: float, goal_region: float,
                  until: float | None = None) -> TrialSummary:
    """Summarise one trace (F, len(TRACE_COLUMNS)) over its window from `start` s.

    The window ends where the centroid first comes within `goal_region` of the goal at or
    after `start`, else at `until` (default: the end of the trace).
    """
    last = len(times) - 1 if until is None else frame_at(times, until)
    first = int(np.searchsorted(times, start - 1e-9))
    if first >= last:
        return TrialSummary(start, start, False, *([math.nan] * 3), 0, 0)
    inside = np.nonzero(trace[first:last + 1, GOAL_DISTANCE] <= goal_region)[0]
    arrived = len(inside) > 0
    end = first + int(inside[0]) if arrived else last
    if end == first:
        return TrialSummary(float(times[first]), float(times[first]), True,
                            *([math.nan] * 3), 0, 0)
    win = trace[first:end + 1]
    dt = float(times[end] - times[first])
    return TrialSummary(
        start_s=float(times[first]), end_s=float(times[end]), arrived=arrived,
        ring_radius=float(win[:, RING_RADIUS].mean()), spread=float(win[:, SPREAD].mean()),
        drift=float(trace[first, GOAL_DISTANCE] - trace[end, GOAL_DISTANCE]) / dt,
        pointing=int(win[:, POINTING].sum()), seeing=int(win[:, SEEING].sum()))


def first_time(values: np.ndarray, times: np.ndarray, limit: float, until: float) -> float:
    """First frame time <= until at which values <= limit; nan if none."""
    last = frame_at(times, until)
    hit = np.nonzero(values[:last + 1] <= limit)[0]
    return float(times[hit[0]]) if len(hit) else math.nan


def success_at(trace: np.ndarray, times: np.ndarray, t: float, n_sheep: int) -> float:
    """Fraction of the sheep within the goal region at time t (s) of the trace."""
    return float(trace[frame_at(times, t), IN_GOAL]) / n_sheep


def mean_sem(values) -> tuple[float, float]:
    """Mean and standard error of the finite values (nan, nan if none)."""
    v = np.asarray([x for x in values if not math.isnan(x)], float)
    if len(v) == 0:
        return math.nan, math.nan
    sem = float(v.std() / math.sqrt(len(v) - 1)) if len(v) > 1 else math.nan
    return float(v.mean()), sem
