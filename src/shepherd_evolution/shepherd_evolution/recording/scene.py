"""The 3D scene of one world state as a `foxglove.SceneUpdate`, for the live view.

Robots are flat discs (cylinders 1 cm high) with a heading arrow, coloured by kind
(shepherds green, sheep red); every shepherd carries a cap in the colour of its current
line-of-sight reading (the colours of Fig. 4). The goal is a blue disc with its dashed
success region; a text shows the sim time and the tick. Entities are in `frame_id` (the sim
node's `world` frame), REP 103 axes, metres. `state` is anything with the fields of
`shepherd_msgs/WorldState` (the rclpy message itself, for instance).
"""
from __future__ import annotations

import math

from foxglove.messages import (ArrowPrimitive, Color, CylinderPrimitive, KeyValuePair,
                               LinePrimitive, LinePrimitiveLineType, Point3, Pose, Quaternion,
                               SceneEntity, SceneUpdate, TextPrimitive, Timestamp, Vector3)

from ..analysis.figures import style

DISC_HEIGHT = 0.01         # m
CAP_SCALE = 0.6            # reading cap radius / robot radius
DASHES = 48                # dashes of the goal-region circle
ROBOTS, GOAL, CLOCK = 'robots', 'goal', 'sim_time'
KIND_SHEPHERD = 0          # shepherd_msgs/WorldState.KIND_SHEPHERD


def rgba(name: str, alpha: float = 1.0):
    """Convert a matplotlib colour name into a foxglove Color."""
    from matplotlib.colors import to_rgba
    r, g, b, _ = to_rgba(name)
    return Color(r=r, g=g, b=b, a=alpha)


class SceneBuilder:
    """Build SceneUpdates; colours are converted once."""

    def __init__(self, robot_radius: float, frame_id: str = 'world'):
        self.radius = float(robot_radius)
        self.frame_id = frame_id
        self.kind = {KIND_SHEPHERD: rgba(style.SHEPHERD_COLOUR), 1: rgba(style.SHEEP_COLOUR)}
        self.reading = [rgba(c) for c in style.READING_COLOURS]
        self.goal = rgba(style.GOAL_COLOUR, 0.85)
        self.region = rgba(style.GOAL_COLOUR)
        self.arrow = rgba('black')
        self.text = rgba('black')
        self._region_key, self._region_line = None, None

    def update(self, state):
        """Return the SceneUpdate of one world state."""
        sec = math.floor(state.sim_time)
        stamp = Timestamp(sec=int(sec), nsec=int(round((state.sim_time - sec) * 1e9)) % 10 ** 9)
        cylinders, arrows = self._robots(state)
        common = {'timestamp': stamp, 'frame_id': self.frame_id, 'frame_locked': False}
        tick = [KeyValuePair(key='tick', value=str(int(state.tick))),
                KeyValuePair(key='sim_time', value=repr(float(state.sim_time)))]
        return SceneUpdate(entities=[
            SceneEntity(id=ROBOTS, cylinders=cylinders, arrows=arrows, metadata=tick, **common),
            SceneEntity(id=GOAL, cylinders=[self._goal_disc(state)],
                        lines=[self._region(state)], **common),
            SceneEntity(id=CLOCK, texts=[self._clock(state)], **common),
        ])

    def _robots(self, state):
        r = self.radius
        size = Vector3(x=2 * r, y=2 * r, z=DISC_HEIGHT)
        cap = Vector3(x=2 * CAP_SCALE * r, y=2 * CAP_SCALE * r, z=DISC_HEIGHT)
        cylinders, arrows, caps = [], [], []
        readings = list(state.reading)
        shepherd = 0
        for x, y, theta, kind in zip(state.x, state.y, state.theta, state.kind):
            cylinders.append(CylinderPrimitive(
                pose=pose(x, y, DISC_HEIGHT / 2, theta), size=size, bottom_scale=1.0,
                top_scale=1.0, color=self.kind.get(int(kind), self.arrow)))
            arrows.append(ArrowPrimitive(
                pose=pose(x, y, DISC_HEIGHT, theta), shaft_length=1.2 * r,
                shaft_diameter=0.25 * r, head_length=0.6 * r, head_diameter=0.6 * r,
                color=self.arrow))
            if int(kind) == KIND_SHEPHERD:
                value = int(readings[shepherd]) if shepherd < len(readings) else 0
                shepherd += 1
                caps.append(CylinderPrimitive(
                    pose=pose(x, y, 1.5 * DISC_HEIGHT, theta), size=cap, bottom_scale=1.0,
                    top_scale=1.0, color=self.reading[value % len(self.reading)]))
        return cylinders + caps, arrows

    def _goal_disc(self, state):
        d = 2 * float(state.goal_radius)
        return CylinderPrimitive(pose=pose(state.goal_x, state.goal_y, DISC_HEIGHT / 4, 0.0),
                                 size=Vector3(x=d, y=d, z=DISC_HEIGHT / 2), bottom_scale=1.0,
                                 top_scale=1.0, color=self.goal)

    def _region(self, state):
        key = (float(state.goal_x), float(state.goal_y), float(state.goal_region_radius))
        if self._region_key != key:             # the goal moves only on a dynamic-goal path
            gx, gy, rr = key
            points = []
            for k in range(DASHES):     # each dash covers half of its 1/DASHES of the circle
                for a in (2 * math.pi * k / DASHES, 2 * math.pi * (k + 0.5) / DASHES):
                    points.append(Point3(x=gx + rr * math.cos(a), y=gy + rr * math.sin(a),
                                         z=0.0))
            self._region_line = LinePrimitive(
                type=LinePrimitiveLineType.LineList, pose=pose(0, 0, 0, 0), thickness=2.0,
                scale_invariant=True, points=points, color=self.region)
            self._region_key = key
        return self._region_line

    def _clock(self, state):
        rr = float(state.goal_region_radius)
        return TextPrimitive(pose=pose(state.goal_x, state.goal_y + rr + 0.3, 0.0, 0.0),
                             billboard=True, font_size=18.0, scale_invariant=True,
                             color=self.text,
                             text=f't = {state.sim_time:7.1f} s   tick {int(state.tick)}')


def pose(x, y, z, theta):
    """Return a foxglove Pose at (x, y, z) m, turned by theta rad about +z."""
    return Pose(position=Vector3(x=float(x), y=float(y), z=float(z)),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2),
                                       w=math.cos(theta / 2)))


def reading_counts(state, sensor_names) -> dict:
    """Count the shepherds that report each reading in this state (the numbers of Fig. 4)."""
    counts = dict.fromkeys(sensor_names, 0)
    for value in state.reading:
        if int(value) < len(sensor_names):
            counts[sensor_names[int(value)]] += 1
    return {'tick': int(state.tick), 'sim_time': float(state.sim_time), **counts}
