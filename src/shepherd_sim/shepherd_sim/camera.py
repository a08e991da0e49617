"""Simulated shepherd cameras: Enki's circular camera, one image row per scene band.

A camera of `width` pixels spans `fov` rad around the robot's heading; column p looks at
a_p = ((width - 1) / 2 - p) * fov / width (column 0 on the robot's left, a_p = 0 exactly at
the centre of an odd width) and covers the interval a_p +- fov / (2 width). Each pixel shows
the object the line-of-sight sensor (docs/MODEL.md) would report for a cone of that interval:
the nearest disc, by centre distance (or surface, with `sensor_depth: surface`), whose
angular span overlaps it; goal ties are broken as the sensor breaks them. So with one pixel
as wide as the sensor cone (the default: fov = width * 2 * sensor_half_angle) the centre
pixel is the direct reading, bit for bit.

The image has `goal_rows` rows on top that show only the goal (a beacon above the robots,
seen through them: the goal detector of Eq. 8), then `rows` identical rows of the scene.
No noise: `sensor_noise` applies to direct readings only.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from numba import njit
import numpy as np

from . import kernels
from .config import MAX_LENGTH, param, validate_fields
from .errors import ConfigError

MAX_TICK_BYTES = 2 ** 28   # the images of all shepherds of one tick, at most (256 MiB)
ENCODINGS = {'rgb8': (0, 1, 2), 'bgr8': (2, 1, 0), 'rgba8': (0, 1, 2, 3), 'bgra8': (2, 1, 0, 3)}
BACKGROUND, SHEEP, SHEPHERD, GOAL = 0, 1, 2, 3   # index of a pixel's object kind (colours)


@dataclass(frozen=True)
class CameraConfig:
    """Geometry, colours and encoding of the simulated cameras (sim_node `camera.*`)."""

    width: int = param(15, 'px', 'pixels per image row', lo=1, hi=4096)
    fov: float = param(0.0, 'rad', 'horizontal field of view; 0 = width * 2 * '
                       'world.sensor_half_angle (one pixel per sensor cone)',
                       lo=0, hi=2 * math.pi)
    rows: int = param(1, 'px', 'image rows showing the scene', lo=1, hi=1024)
    goal_rows: int = param(1, 'px', 'image rows on top showing only the goal (goal detector)',
                           lo=0, hi=1024)
    origin_offset: float = param(-1.0, 'm', 'camera position ahead of the robot centre; '
                                 '< 0 = where world.sensor_origin puts the sensor',
                                 lo=-MAX_LENGTH, hi=MAX_LENGTH)
    encoding: str = param('rgb8', '', 'pixel encoding of the images',
                          choices=tuple(ENCODINGS))
    background_color: str = param('#808080', '', 'colour of empty pixels (#rrggbb)')
    sheep_color: str = param('#d62828', '', 'colour of sheep (#rrggbb)')
    shepherd_color: str = param('#2ca02c', '', 'colour of shepherds (#rrggbb)')
    goal_color: str = param('#1f4fe0', '', 'colour of the goal (#rrggbb)')

    def __post_init__(self):
        validate_fields(self, 'camera.')
        self.palette()

    def tick_bytes(self, n_shepherds: int) -> int:
        """Bytes of the images of `n_shepherds` cameras (one tick)."""
        return n_shepherds * (self.rows + self.goal_rows) * self.width * len(
            ENCODINGS[self.encoding])

    def check_budget(self, n_shepherds: int) -> None:
        """Refuse cameras whose images of one tick would exceed MAX_TICK_BYTES."""
        size = self.tick_bytes(n_shepherds)
        if size > MAX_TICK_BYTES:
            raise ConfigError(f'camera images of {n_shepherds} shepherds take {size} bytes a '
                              f'tick (camera.width x (camera.rows + camera.goal_rows) x '
                              f'channels each); at most {MAX_TICK_BYTES}')

    def palette(self) -> np.ndarray:
        """(4, 3) uint8 RGB colours indexed by BACKGROUND, SHEEP, SHEPHERD, GOAL."""
        names = ('background_color', 'sheep_color', 'shepherd_color', 'goal_color')
        return np.array([parse_color(getattr(self, n), 'camera.' + n) for n in names],
                        np.uint8)

    @property
    def height(self) -> int:
        return self.goal_rows + self.rows

    def field_of_view(self, world) -> float:
        """Return the fov in rad, the default (0) resolved against a WorldConfig."""
        return self.fov if self.fov > 0 else self.width * 2.0 * world.sensor_half_angle


def parse_color(text: str, name: str = 'colour') -> tuple[int, int, int]:
    """Parse '#rrggbb' into (r, g, b); anything else is a ConfigError naming the value."""
    s = text.strip() if isinstance(text, str) else ''
    if len(s) == 7 and s[0] == '#':
        try:
            return int(s[1:3], 16), int(s[3:5], 16), int(s[5:7], 16)
        except ValueError:
            pass
    raise ConfigError(f'{name}={text!r} must be a colour #rrggbb (hex digits)')


@njit(cache=True)
def _render(pos, cs, m, r, gx, gy, rg, offset, cos_a, sin_a, half, tan_half, surface,
            goal_wins_ties, kinds):
    """kinds[i, 0, p]: the goal detector's pixel p of shepherd i, kinds[i, 1, p]: the scene's."""
    N = pos.shape[0]
    for i in range(m):
        c0 = cs[i, 0]
        s0 = cs[i, 1]
        ox = pos[i, 0] + offset * c0
        oy = pos[i, 1] + offset * s0
        for p in range(cos_a.shape[0]):
            c = c0 * cos_a[p] - s0 * sin_a[p]
            s = s0 * cos_a[p] + c0 * sin_a[p]
            best = math.inf
            kind = BACKGROUND
            for j in range(N):
                if j == i:
                    continue
                d = kernels.sight_in_cone(ox, oy, c, s, pos[j, 0], pos[j, 1], r, half, tan_half,
                                          surface)
                if d < best:
                    best = d
                    kind = SHEPHERD if j < m else SHEEP
            dg = kernels.sight_in_cone(ox, oy, c, s, gx, gy, rg, half, tan_half, surface)
            kinds[i, 0, p] = GOAL if dg < math.inf else BACKGROUND
            if dg < best or (goal_wins_ties and dg < math.inf and dg == best):
                kind = GOAL
            kinds[i, 1, p] = kind


class Camera:
    """The cameras of every shepherd of one scenario; `render` draws them all at once."""

    def __init__(self, scenario, config: CameraConfig | None = None):
        self.config = cfg = config or CameraConfig()
        w = scenario.world
        self.m = scenario.n_shepherds
        self.fov = cfg.field_of_view(w)
        step = self.fov / cfg.width
        angles = ((cfg.width - 1) / 2.0 - np.arange(cfg.width)) * step
        self.angles = angles
        self._cos = np.cos(angles)
        self._sin = np.sin(angles)
        self._half = 0.5 * step
        self._tan = math.tan(self._half)
        front = w.robot_radius if w.sensor_origin == 'front' else 0.0
        self._offset = cfg.origin_offset if cfg.origin_offset >= 0 else front
        self._r = w.robot_radius
        self._goal_r = scenario.goal_radius
        self._surface = int(w.sensor_depth == 'surface')
        self._goal_ties = scenario.sensor_states == 6   # Eq. 8 hides an agent level with the goal
        palette = cfg.palette()
        if len(ENCODINGS[cfg.encoding]) == 4:
            palette = np.concatenate([palette, np.full((4, 1), 255, np.uint8)], axis=1)
        self._pixels = np.ascontiguousarray(palette[:, list(ENCODINGS[cfg.encoding])])
        self._repeats = np.array([cfg.goal_rows, cfg.rows])
        self._kinds = np.zeros((self.m, 2, cfg.width), np.uint8)
        n = scenario.n_agents   # compile (or load) the renderer now, not in the first tick
        self.kinds(np.zeros((n, 2)), np.tile([1.0, 0.0], (n, 1)), (0.0, 0.0))

    def kinds(self, pos, cs, goal) -> np.ndarray:
        """(m, 2, width) object kinds: row 0 the goal detector, row 1 the scene."""
        return self._draw(pos, cs, goal).copy()

    def _draw(self, pos, cs, goal) -> np.ndarray:
        _render(np.ascontiguousarray(pos, np.float64), np.ascontiguousarray(cs, np.float64),
                self.m, self._r, float(goal[0]), float(goal[1]), self._goal_r, self._offset,
                self._cos, self._sin, self._half, self._tan, self._surface, self._goal_ties,
                self._kinds)
        return self._kinds

    def render(self, pos, cs, goal) -> np.ndarray:
        """(m, height, width, channels) uint8 images in the configured encoding."""
        return self._pixels[np.repeat(self._draw(pos, cs, goal), self._repeats, axis=1)]

    def render_world(self, world) -> np.ndarray:
        """Render the images of a `shepherd_sim.world.World` at its current tick."""
        return self.render(world.pos, world.heading_vectors(), world.goal)
