"""What a complete recording of one trial holds, tick by tick, and what a recording lacks.

A trial of T ticks after `reset_world` publishes, in the sim's namespace NS:
`NS/shepherd_<i>/line_of_sight` and the controllers' `NS/shepherd_<i>/wheel_cmd` at ticks
0..T-1 (with camera sensing also `NS/shepherd_<i>/camera/image_raw`); `NS/world_state` and the
clock topic at ticks 0..T (the reset's tick 0, then every tick); `NS/markers`,
`NS/shepherds/poses`, `NS/sheep/poses` at tick 0, every `publish_every` ticks and at the end;
`NS/trial_result` once. A recorder is not told `publish_every`: it expects the visualisation
topics it records at tick 0, at T and at the multiples of the greatest common divisor of the
other ticks it got (`recorded_viz_ticks`). A message's tick is round(stamp / control period)
(`stamps`). A recording is complete when each of these topics holds every one of its ticks,
counted over the topic's last run of non-decreasing stamps (earlier trials and the sim's
start-up state come before the trial's reset, when the stamps go back), and the
trial_result is there.
"""
from __future__ import annotations

VIZ_TOPICS = ('markers', 'shepherds/poses', 'sheep/poses')


def _absolute(namespace: str, name: str) -> str:
    if name.startswith('/'):
        return name
    ns = (namespace or '').strip('/')
    return f'/{ns}/{name}' if ns else f'/{name}'


def viz_ticks(ticks: int, publish_every: int) -> list[int]:
    """Ticks of the visualisation messages of a T-tick trial: 0, every publish_every-th, T."""
    out = list(range(0, ticks + 1, publish_every))
    return out if out[-1] == ticks else out + [ticks]


def recorded_viz_ticks(got, ticks: int) -> list[int]:
    """Return the visualisation ticks a recorder expects of a T-tick trial, given `got`.

    The ticks between 0 and T come every publish_every ticks, taken as the greatest common
    divisor of those received (T when none was): a lost one is a gap in them, unless every
    one between the first and the last was lost.
    """
    from math import gcd
    step = 0
    for k in got:
        if 0 < k < ticks:
            step = gcd(step, k)
    return viz_ticks(ticks, step or ticks)


def viz_count(ticks: int, publish_every: int) -> int:
    return len(viz_ticks(ticks, publish_every))


def expected_ticks(namespace: str, n_shepherds: int, ticks: int, *,
                   clock_topic: str = '/clock', publish_every: int | None = None,
                   camera: bool = False) -> dict:
    """Map each per-tick topic of the trial -> the ticks a complete recording holds.

    `publish_every=None` leaves out the visualisation topics; `clock_topic=''` the clock;
    `camera` adds the camera images.
    """
    from shepherd_sim.conversions import CAMERA_IMAGE, LINE_OF_SIGHT, robot_topic, WHEEL_CMD
    out = {}
    names = (LINE_OF_SIGHT, WHEEL_CMD) + ((CAMERA_IMAGE,) if camera else ())
    for i in range(n_shepherds):
        for name in names:
            out[_absolute(namespace, robot_topic(i, name))] = range(ticks)
    out[_absolute(namespace, 'world_state')] = range(ticks + 1)
    if clock_topic:
        out[_absolute(namespace, clock_topic)] = range(ticks + 1)
    if publish_every is not None:
        for name in VIZ_TOPICS:
            out[_absolute(namespace, name)] = viz_ticks(ticks, publish_every)
    return out


def result_topic(namespace: str) -> str:
    return _absolute(namespace, 'trial_result')


def expected_counts(namespace: str, n_shepherds: int, ticks: int, *,
                    clock_topic: str = '/clock', publish_every: int | None = None,
                    camera: bool = False) -> dict:
    """Map topic -> messages a complete recording of the trial holds at least."""
    out = {t: len(k) for t, k in expected_ticks(
        namespace, n_shepherds, ticks, clock_topic=clock_topic, publish_every=publish_every,
        camera=camera).items()}
    out[result_topic(namespace)] = 1
    return out


def got_ticks(stamps, period_ns: float) -> set[int]:
    """Ticks of the trial's messages: their stamps (ns) over the last run, per period."""
    return {round(s / period_ns) for s in last_run(stamps)}


def last_run(stamps) -> list[int]:
    """Return the stamps from the last time they went back (a reset) on."""
    start = 0
    for k in range(1, len(stamps)):
        if stamps[k] < stamps[k - 1]:
            start = k
    return list(stamps[start:])


def lost_ticks(stamps: dict, expected: dict, control_period: float) -> list[tuple]:
    """List (topic, missing ticks, expected count) of every topic that lacks ticks.

    `stamps`: topic -> stamps (ns) in arrival order; `expected`: `expected_ticks`.
    """
    period_ns = control_period * 1e9
    out = []
    for topic, want in expected.items():
        got = got_ticks(stamps.get(topic, ()), period_ns)
        missing = [k for k in want if k not in got]
        if missing:
            out.append((topic, missing, len(want)))
    return out


def ranges(ticks: list[int]) -> str:
    """'3-7, 9, 12-20' of sorted ticks."""
    parts, k = [], 0
    while k < len(ticks):
        j = k
        while j + 1 < len(ticks) and ticks[j + 1] == ticks[j] + 1:
            j += 1
        parts.append(str(ticks[k]) if j == k else f'{ticks[k]}-{ticks[j]}')
        k = j + 1
    return ', '.join(parts)


def describe(lost: list[tuple], limit: int = 6) -> str:
    """One line: 'T1 lost 91 of 300 ticks (209-299); T2 ...' (the first `limit` topics)."""
    parts = [f'{topic} lost {len(missing)} of {n} ticks ({ranges(missing)})'
             for topic, missing, n in lost[:limit]]
    if len(lost) > limit:
        parts.append(f'and {len(lost) - limit} more topics')
    return '; '.join(parts)


def trial_lost(recorder):
    """Return what a recording ended by a TrialResult lacks of the trial (`lost_ticks`).

    None when no TrialResult of a trial that ran ended it (nothing to compare with).
    """
    from .reader import deserialize
    stop = recorder.stop_message if recorder is not None else None
    if stop is None or not stop.msgtype.endswith('/TrialResult'):
        return None
    trial = deserialize(stop)
    if trial.ticks == 0:
        return None
    stamps = recorder.stamp_lists()
    expected, period = trial_expected(trial, result_namespace(stop.topic), stamps,
                                      recorder.wants)
    return lost_ticks(stamps, expected, period)


def result_namespace(topic: str) -> str:
    """Return the namespace of a trial_result topic ('' for the root)."""
    return topic.rstrip('/').rsplit('/', 1)[0]


def trial_expected(trial, namespace: str, stamps: dict, wants) -> tuple[dict, float]:
    """(`expected_ticks`, control period) of a finished trial for a subscriber of its topics.

    `trial`: its TrialResult (ticks > 0); `stamps`: topic -> stamps received, which tell
    whether the graph has a clock and cameras; `wants(topic)`: whether the subscriber takes a
    visualisation topic (expected at `recorded_viz_ticks`).
    """
    camera = f'{namespace}/shepherd_0/camera/image_raw' in stamps
    expected = expected_ticks(
        namespace, trial.n_shepherds, trial.ticks,
        clock_topic='/clock' if '/clock' in stamps else '', camera=camera)
    period = trial.sim_time / trial.ticks
    for name in VIZ_TOPICS:   # the last ones are published just before the TrialResult
        topic = _absolute(namespace, name)
        if wants(topic):
            got = got_ticks(stamps.get(topic, ()), period * 1e9)
            expected[topic] = recorded_viz_ticks(got, trial.ticks)
    return expected, period


def bag_stamps(path, topics) -> dict:
    """Map topic -> stamps (ns) of its messages in a bag, in log-time (arrival) order."""
    from .reader import iter_messages
    from .stamps import read_stamp, stamp_offset
    out = {t: [] for t in topics}
    for m in iter_messages(path, list(topics)):
        offset = stamp_offset(m.msgtype)
        stamp = read_stamp(m.data, offset) if offset is not None else None
        if stamp is not None:
            out[m.topic].append(stamp)
    return out
