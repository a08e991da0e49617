"""What a complete recording of one lockstep trial holds, and what a bag lacks of it.

A trial of T ticks after `reset_world` publishes, in the sim's namespace NS:
`NS/shepherd_<i>/line_of_sight` and the controllers' `NS/shepherd_<i>/wheel_cmd` T times
each (ticks 0..T-1); `NS/world_state` and the clock topic T + 1 times (the reset's tick 0,
then every tick); `NS/markers`, `NS/shepherds/poses`, `NS/sheep/poses` at tick 0, every
`publish_every` ticks and at the end; `NS/trial_result` once. A bag may hold more (the sim's
start-up state, earlier trials), never less.
"""
from __future__ import annotations

VIZ_TOPICS = ('markers', 'shepherds/poses', 'sheep/poses')


def _absolute(namespace: str, name: str) -> str:
    if name.startswith('/'):
        return name
    ns = (namespace or '').strip('/')
    return f'/{ns}/{name}' if ns else f'/{name}'


def viz_count(ticks: int, publish_every: int) -> int:
    """Visualisation messages of a T-tick trial: tick 0, every publish_every-th, the last."""
    return 1 + ticks // publish_every + (1 if ticks % publish_every else 0)


def expected_counts(namespace: str, n_shepherds: int, ticks: int, *,
                    clock_topic: str = '/clock', publish_every: int | None = None) -> dict:
    """Map topic -> messages a complete recording of the trial holds at least.

    `publish_every=None` leaves out the visualisation topics; `clock_topic=''` the clock.
    """
    from shepherd_sim.conversions import LINE_OF_SIGHT, robot_topic, WHEEL_CMD
    out = {}
    for i in range(n_shepherds):
        for name in (LINE_OF_SIGHT, WHEEL_CMD):
            out[_absolute(namespace, robot_topic(i, name))] = ticks
    out[_absolute(namespace, 'world_state')] = ticks + 1
    if clock_topic:
        out[_absolute(namespace, clock_topic)] = ticks + 1
    if publish_every is not None:
        for name in VIZ_TOPICS:
            out[_absolute(namespace, name)] = viz_count(ticks, publish_every)
    out[_absolute(namespace, 'trial_result')] = 1
    return out


def shortfalls(counts: dict, expected: dict) -> list[tuple[str, int, int]]:
    """List (topic, recorded, expected) of every topic with fewer messages than expected."""
    return [(topic, int(counts.get(topic, 0)), n) for topic, n in expected.items()
            if counts.get(topic, 0) < n]


def describe(short: list[tuple[str, int, int]], limit: int = 6) -> str:
    """One line: 'T1 R1 of E1, T2 R2 of E2, ...' (the first `limit`, then how many more)."""
    parts = [f'{topic} {got} of {want}' for topic, got, want in short[:limit]]
    if len(short) > limit:
        parts.append(f'and {len(short) - limit} more topics')
    return ', '.join(parts)
