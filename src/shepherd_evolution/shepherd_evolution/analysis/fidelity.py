"""The fidelity study of docs/FIDELITY.md: modelling choices tested one at a time.

Each variant is a set of WorldConfig overrides applied to the paper's scenario
(m = 10, n = 20, 1500 s). `run_study` evaluates a controller (Table 1 by default) on the
same trial seeds in every variant and reports success and flock compactness.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
import math
from pathlib import Path

from shepherd_sim.config import ScenarioConfig
from shepherd_sim.engines import make_engine
from shepherd_sim.seeding import trial_seeds

# Eqs. 3-4 and the sensor read literally: every agent repels every sheep, fy to the left,
# a thin ray from the robot's centre. Everything else as in WorldConfig's defaults.
PRINTED = {'sheep_turn_sign': 1.0, 'sheep_u': 0.02, 'sheep_sheep_range': math.inf,
           'sheep_shepherd_range': math.inf, 'sheep_fear_overrides': False,
           'sensor_origin': 'centre', 'sensor_half_angle': 0.0}
CAMERA = {'sensor_origin': 'front', 'sensor_half_angle': 0.1}
MDMC = {'sheep_turn_sign': -1.0}
LOCAL = {'sheep_sheep_range': 0.1}
M3 = {**CAMERA, **MDMC, **LOCAL}
FEAR = {'sheep_shepherd_range': 0.5, 'sheep_fear_overrides': True}
CHOSEN = {**M3, **FEAR}
FYP = {'sheep_sheep_range': 0.1, 'sheep_shepherd_range': 0.5}

# name -> (what it tests, overrides on top of PRINTED)
VARIANTS = {
    # one change at a time from the literal reading
    'printed': ('Eqs. 3-4 and the sensor as printed (thin ray from the centre)', {}),
    'printed+camera': ('+ Enki-like camera: from the front edge, +-0.1 rad', CAMERA),
    'printed+wide_camera': ('+ e-puck default camera, +-30 deg', {
        'sensor_origin': 'front', 'sensor_half_angle': math.pi / 6}),
    'printed+front_ray': ('+ ray from the front edge', {'sensor_origin': 'front'}),
    'printed+cone0.05': ('+ cone of +-0.05 rad', {'sensor_half_angle': 0.05}),
    'printed+mdmc': ('+ MDMC sign: sheep turn towards the force', MDMC),
    'printed+local': ('+ sheep repel sheep only within 10 cm', LOCAL),
    'printed+fyp_ranges': ('+ sheep < 10 cm, shepherds < 50 cm (FYP_Simulation)', FYP),
    'printed+u0': ('+ no forward speed (u = 0)', {'sheep_u': 0.0}),
    'printed+units_dm': ('+ Eq. 3 distances in dm', {'sheep_force_unit': 0.1}),
    'printed+units_m': ('+ Eq. 3 distances in m', {'sheep_force_unit': 1.0}),
    'printed+occlusion': ('+ sheep see only unoccluded agents', {'sheep_occlusion': True}),
    'printed+solid_goal': ('+ solid goal', {'goal_solid': True}),
    'printed+step_noise': ('+ wheel noise every physics step', {'wheel_noise_model': 'per_step'}),
    # m3: the three necessary choices, and each of them taken away
    'm3': ('camera + MDMC sign + sheep-sheep range 10 cm', M3),
    'm3-camera': ('m3, thin ray from the centre', {**MDMC, **LOCAL}),
    'm3-camera_width': ('m3, thin ray from the front edge', {
        **M3, 'sensor_half_angle': 0.0}),
    'm3-mdmc': ('m3, printed sign', {**CAMERA, **LOCAL}),
    'm3-local': ('m3, sheep repel all sheep', {**CAMERA, **MDMC}),
    # robustness of m3
    'm3_cone0.05': ('m3, +-0.05 rad', {**M3, 'sensor_half_angle': 0.05}),
    'm3_cone0.2': ('m3, +-0.2 rad', {**M3, 'sensor_half_angle': 0.2}),
    'm3_centre': ('m3, camera at the centre', {**M3, 'sensor_origin': 'centre'}),
    'm3_local0.2': ('m3, sheep-sheep range 20 cm', {**M3, 'sheep_sheep_range': 0.2}),
    'm3_shepherd0.5': ('m3, shepherds seen within 50 cm', {
        **M3, 'sheep_shepherd_range': 0.5}),
    'm3_step_noise': ('m3, wheel noise every physics step', {
        **M3, 'wheel_noise_model': 'per_step'}),
    'm3_euler': ('m3, Euler instead of mid-step heading', {
        **M3, 'integrator': 'euler'}),
    'm3_solid_goal': ('m3, solid goal', {**M3, 'goal_solid': True}),
    'm3_no_contacts': ('m3, robots pass through each other', {
        **M3, 'collisions': 'none'}),
    'm3_surface_depth': ('m3, nearest surface decides occlusion', {
        **M3, 'sensor_depth': 'surface'}),
    # the default: m3 plus FYP_Simulation's shepherd range and fear rule
    'chosen': ('m3 + shepherds seen within 50 cm, silencing sheep-sheep repulsion (default)',
               CHOSEN),
    # the alternative that also works: FYP_Simulation's sheep
    'fyp_sheep': ('sheep < 10 cm, shepherds < 50 cm, u = 0, printed sign, thin ray',
                  {**FYP, 'sheep_u': 0.0}),
}


@dataclass
class VariantResult:
    name: str
    description: str
    trials: int
    success_mean: float
    success_std: float
    spread_mean: float
    centroid_distance_mean: float
    fitness_mean: float


def variant_scenario(name: str, base: ScenarioConfig | None = None) -> ScenarioConfig:
    base = base or ScenarioConfig()
    return base.replace(**{**PRINTED, **VARIANTS[name][1]})


def run_variant(name, controller, trials, seed=1, engine='fast', base=None) -> VariantResult:
    """`engine`: a name for make_engine, or an engine object."""
    scn = variant_scenario(name, base)
    eng = make_engine(engine) if isinstance(engine, str) else engine
    return variant_result(name, eng.run(scn, controller, trial_seeds(seed, trials)))


def run_variants_on_cluster(names, controller, trials, seed, engine, base=None,
                            progress=None):
    """Every variant's trials at once on a ClusterEngine; VariantResults in the order given."""
    seeds = trial_seeds(seed, trials)
    batches = [(variant_scenario(n, base), controller, seeds, False, 0) for n in names]
    res = engine.run_many(batches, progress=progress)
    return [variant_result(n, r) for n, r in zip(names, res)]


def variant_result(name, res) -> VariantResult:
    s = res.summary()
    return VariantResult(name, VARIANTS[name][0], s['trials'], s['success_mean'],
                         s['success_std'], s['spread_mean'], s['centroid_distance_mean'],
                         s['fitness_mean'])


def write_csv(rows: list[VariantResult], path: Path) -> None:
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(list(VariantResult.__dataclass_fields__))
        for r in rows:
            w.writerow([getattr(r, k) for k in VariantResult.__dataclass_fields__])
