"""Camera image -> line-of-sight reading I (Eqs. 1 and 8): what a real e-puck computes.

Geometry: the image spans `fov` rad horizontally, column 0 on the robot's left; column p
looks at a_p = ((width - 1) / 2 - p) * fov / width (the simulated cameras of
`shepherd_sim.camera` use the same rule). The line-of-sight cone is the set of columns with
|a_p - cone_centre| <= cone_half_angle (at least the column nearest to cone_centre), within
the image rows of `scene_rows` (fractions of the height from the top; row k is in [lo, hi)
when its centre (k + 0.5) / height is).

Classification: each pixel of the cone is converted to HSV and matched against the colour
classes (sheep, shepherd, goal; hue in degrees, a range with lo > hi wraps through 0,
saturation and value in [0, 1]). A class is seen when at least `min_pixels` pixels match it;
of the classes seen, the one with the most pixels wins (ties: shepherd, then sheep, then
goal); none seen is NOTHING. With `sensor_states: 6` the rows of `goal_rows` are a separate
goal detector (the goal seen through robots, e.g. a beacon above them): the reading is Eq. 8,
the scene's agent (a goal in the scene hides agents behind it) combined with "goal seen".

Tick: tick = round(stamp / control_period), the stamp in integer ns. The simulator stamps
the image of tick k with k * control_period exactly, so the tick is recovered; on a robot the
stamp is the camera's clock and the tick is only a label for the answer.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
import math

from numba import njit
import numpy as np
from shepherd_sim import paper
from shepherd_sim.errors import ConfigError

CHANNELS = {'rgb8': (3, (0, 1, 2)), 'bgr8': (3, (2, 1, 0)), 'rgba8': (4, (0, 1, 2)),
            'bgra8': (4, (2, 1, 0))}
CLASSES = ('shepherd', 'sheep', 'goal')          # the tie order of the pixel vote
READING_OF = {'shepherd': paper.SHEPHERD, 'sheep': paper.SHEEP, 'goal': paper.GOAL}
_VOTE_READING = np.array([READING_OF[n] for n in CLASSES] + [paper.NOTHING])


class ImageError(ValueError):
    """An image that cannot be classified (bad encoding, size or layout)."""


def _hsv_range(values, name):
    v = [float(x) for x in values] if not isinstance(values, (str, bytes)) else []
    if len(v) != 6 or not all(math.isfinite(x) for x in v):
        raise ConfigError(f'{name}={list(values) if v else values!r} must be 6 numbers: '
                          'hue_lo hue_hi (deg) sat_lo sat_hi val_lo val_hi (0..1)')
    if not (0 <= v[0] <= 360 and 0 <= v[1] <= 360):
        raise ConfigError(f'{name}: hue bounds {v[0]}, {v[1]} must be in [0, 360] degrees')
    for lo, hi, what in ((v[2], v[3], 'saturation'), (v[4], v[5], 'value')):
        if not 0 <= lo <= hi <= 1:
            raise ConfigError(f'{name}: {what} bounds {lo}, {hi} must satisfy 0 <= lo <= hi <= 1')
    return tuple(v)


@dataclass(frozen=True)
class ClassifierConfig:
    """Parameters of the classifier; each field is a `line_of_sight_node` parameter."""

    fov: float = 3.0                  # rad, horizontal field of view of the image
    cone_half_angle: float = 0.1      # rad, half-width of the line-of-sight cone
    cone_centre: float = 0.0          # rad, direction of the cone (positive: to the left)
    scene_rows: tuple = (0.5, 1.0)    # fractions of the height (top = 0) seeing the scene
    goal_rows: tuple = (0.0, 0.5)     # rows of the goal detector; () = none
    sensor_states: int = 4            # 4 (Eq. 1) or 6 (Eq. 8, needs goal_rows)
    min_pixels: int = 1               # pixels of a class needed to see it
    sheep_hsv: tuple = (340.0, 20.0, 0.5, 1.0, 0.25, 1.0)
    shepherd_hsv: tuple = (90.0, 150.0, 0.4, 1.0, 0.25, 1.0)
    goal_hsv: tuple = (200.0, 250.0, 0.5, 1.0, 0.25, 1.0)

    def __post_init__(self):
        if not (isinstance(self.fov, (int, float)) and 0 < self.fov <= 2 * math.pi):
            raise ConfigError(f'fov={self.fov!r} must be in (0, 2 pi] rad')
        if not (isinstance(self.cone_half_angle, (int, float))
                and 0 <= self.cone_half_angle < math.pi):
            raise ConfigError(f'cone_half_angle={self.cone_half_angle!r} must be in [0, pi) rad')
        if not (isinstance(self.cone_centre, (int, float)) and math.isfinite(self.cone_centre)):
            raise ConfigError(f'cone_centre={self.cone_centre!r} must be a number (rad)')
        for name in ('scene_rows', 'goal_rows'):
            band = tuple(float(x) for x in getattr(self, name))
            if name == 'goal_rows' and band == ():
                continue
            if len(band) != 2 or not 0 <= band[0] < band[1] <= 1:
                raise ConfigError(f'{name}={list(band)} must be [lo, hi] with 0 <= lo < hi <= 1 '
                                  '(fractions of the image height from the top)'
                                  + ('; [] = no goal detector' if name == 'goal_rows' else ''))
            object.__setattr__(self, name, band)
        if self.sensor_states not in paper.SENSOR_STATES:
            raise ConfigError(f'sensor_states={self.sensor_states!r} is not allowed; '
                              'choose one of: 4, 6')
        if self.sensor_states == 6 and not self.goal_rows:
            raise ConfigError('sensor_states=6 needs a goal detector: set goal_rows to [lo, hi]')
        if isinstance(self.min_pixels, bool) or not isinstance(self.min_pixels, int) \
                or self.min_pixels < 1:
            raise ConfigError(f'min_pixels={self.min_pixels!r} must be an integer >= 1')
        for name in ('sheep_hsv', 'shepherd_hsv', 'goal_hsv'):
            object.__setattr__(self, name, _hsv_range(getattr(self, name), name))

    @classmethod
    def from_dict(cls, values) -> 'ClassifierConfig':
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f'unknown classifier parameter {unknown[0]}; '
                              f'allowed: {", ".join(sorted(known))}')
        return cls(**values)

    def to_dict(self) -> dict:
        """Parameter values (lists for the tuples), as a node or params file takes them."""
        return {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
                for f in fields(self)}


def decode(encoding: str, width: int, height: int, step: int, data) -> np.ndarray:
    """Return an image message's pixels as (height, width, 3) uint8 RGB; ImageError if bad."""
    if encoding not in CHANNELS:
        raise ImageError(f'encoding {encoding!r} is not supported; allowed: '
                         f'{", ".join(CHANNELS)}')
    channels, order = CHANNELS[encoding]
    if width <= 0 or height <= 0:
        raise ImageError(f'empty image ({width} x {height} pixels)')
    if step < width * channels:
        raise ImageError(f'step {step} is smaller than width {width} x {channels} bytes')
    buf = np.frombuffer(data, np.uint8) if not isinstance(data, np.ndarray) else data
    if buf.size != step * height:
        raise ImageError(f'{buf.size} bytes of data do not match step {step} x height {height}')
    rows = buf.reshape(height, step)[:, :width * channels].reshape(height, width, channels)
    return rows[:, :, list(order)]


def tick_from_stamp(stamp_ns: int, control_period: float) -> int:
    """Return the tick of a stamp: round(stamp / control_period), in integer ns."""
    period = int(round(control_period * 1e9))
    return int((int(stamp_ns) + period // 2) // period)


class Classifier:
    """Classify images of any size with one ClassifierConfig (geometry cached per size)."""

    def __init__(self, config: ClassifierConfig | None = None):
        self.config = cfg = config or ClassifierConfig()
        self._table = np.array([getattr(cfg, f'{name}_hsv') for name in CLASSES], np.float64)
        self._geometry = {}
        self.readings(np.zeros((1, 1, 1, 3), np.uint8))   # compile now, not on the first image

    def _layout(self, height, width):
        key = (height, width)
        if key not in self._geometry:
            cfg = self.config
            angles = ((width - 1) / 2.0 - np.arange(width)) * (cfg.fov / width)
            off = np.abs(angles - cfg.cone_centre)
            cols = np.flatnonzero(off <= cfg.cone_half_angle)
            if cols.size == 0:
                cols = np.array([int(np.argmin(off))])
            self._geometry[key] = (cols[0], cols[-1] + 1, _band(cfg.scene_rows, height),
                                   _band(cfg.goal_rows, height) if cfg.goal_rows else None)
        return self._geometry[key]

    def reading(self, rgb: np.ndarray) -> int:
        """Return the reading I of one (height, width, 3) RGB image."""
        return int(self.readings(rgb[None])[0])

    def readings(self, images: np.ndarray) -> np.ndarray:
        """Return the readings I of (k, height, width, 3) RGB images of one size (int64)."""
        cfg = self.config
        c0, c1, scene, goal = self._layout(*images.shape[1:3])
        counts = np.zeros((images.shape[0], 4), np.int64)
        _count(np.ascontiguousarray(images), c0, c1, scene[0], scene[1],
               goal if goal is not None else (0, 0), self._table, counts)
        # classes with fewer than min_pixels drop out (-1); ties go to the first in CLASSES;
        # column 3 (0 votes) is NOTHING, which wins only when no class is seen
        votes = np.where(counts >= cfg.min_pixels, counts, -1)
        votes[:, 3] = 0
        kind = _VOTE_READING[np.argmax(votes, axis=1)]
        if cfg.sensor_states == 4:
            return kind
        agent = np.where(kind == paper.GOAL, paper.NOTHING, kind)
        with_goal = np.where(agent == paper.NOTHING, paper.GOAL, agent + 3)
        return np.where(counts[:, 3] >= cfg.min_pixels, with_goal, agent)


def _band(band, height):
    centres = (np.arange(height) + 0.5) / height
    rows = np.flatnonzero((centres >= band[0]) & (centres < band[1]))
    if rows.size == 0:   # a band thinner than a row: the row holding its middle
        rows = np.array([min(height - 1, int(0.5 * (band[0] + band[1]) * height))])
    return rows[0], rows[-1] + 1


@njit(cache=True)
def hsv(r, g, b):
    """Hue (deg, [0, 360)), saturation and value ([0, 1]) of one 8-bit RGB pixel."""
    v = max(r, g, b)
    chroma = v - min(r, g, b)
    if chroma == 0:
        return 0.0, 0.0, v / 255.0
    if v == r:
        h = (g - b) / chroma
    elif v == g:
        h = 2.0 + (b - r) / chroma
    else:
        h = 4.0 + (r - g) / chroma
    return (60.0 * h) % 360.0, chroma / v, v / 255.0


@njit(cache=True)
def _is(h, s, v, t, k):
    """Pixel (h, s, v) is in colour class k of table t (rows: hue lo, hi, sat lo, hi, ...)."""
    if t[k, 0] <= t[k, 1]:
        if h < t[k, 0] or h > t[k, 1]:
            return False
    elif h < t[k, 0] and h > t[k, 1]:
        return False
    return t[k, 2] <= s and s <= t[k, 3] and t[k, 4] <= v and v <= t[k, 5]


@njit(cache=True)
def _count(images, c0, c1, s0, s1, goal, table, counts):
    """Count the pixels of each class in the cone: scene (CLASSES order), then goal detector.

    counts[i, :3]: scene rows s0..s1, counts[i, 3]: goal pixels in the goal rows; columns c0..c1.
    """
    g0, g1 = goal
    for i in range(images.shape[0]):
        for row in range(min(s0, g0 if g1 > g0 else s0), max(s1, g1)):
            in_scene = s0 <= row < s1
            in_goal = g0 <= row < g1
            for col in range(c0, c1):
                h, s, v = hsv(float(images[i, row, col, 0]), float(images[i, row, col, 1]),
                              float(images[i, row, col, 2]))
                if in_scene:
                    for k in range(3):
                        if _is(h, s, v, table, k):
                            counts[i, k] += 1
                if in_goal and _is(h, s, v, table, 2):
                    counts[i, 3] += 1


def matching_sim(camera, scenario) -> ClassifierConfig:
    """Return the classifier for the sim's cameras (a shepherd_sim CameraConfig) in `scenario`.

    The cone is the sensor's (world.sensor_half_angle), the rows are the camera's scene and
    goal rows, the colour classes are hue +- 20 deg around the camera's colours.
    """
    from shepherd_sim.camera import parse_color
    height = camera.goal_rows + camera.rows
    classes = {}
    for name in CLASSES:
        h, s, v = hsv(*(float(c) for c in parse_color(getattr(camera, f'{name}_color'))))
        classes[f'{name}_hsv'] = ((h - 20) % 360, (h + 20) % 360, max(0.0, s - 0.25), 1.0,
                                  max(0.0, v - 0.25), 1.0)
    return ClassifierConfig(
        fov=camera.field_of_view(scenario.world),
        cone_half_angle=scenario.world.sensor_half_angle,
        scene_rows=(camera.goal_rows / height, 1.0),
        goal_rows=(0.0, camera.goal_rows / height) if camera.goal_rows else (),
        sensor_states=scenario.sensor_states, **classes)


def sim_sensing_parameters(camera, scenario) -> dict:
    """Return line_of_sight_node parameters for the sim's cameras: `matching_sim`, tick period.

    What `shepherd run --sensing camera` and the launch files give every line_of_sight_node;
    ranges as lists, so that a params file written from them is plain YAML.
    """
    values = {k: list(v) if isinstance(v, tuple) else v
              for k, v in matching_sim(camera, scenario).to_dict().items()}
    return dict(values, control_period=scenario.world.control_period)
