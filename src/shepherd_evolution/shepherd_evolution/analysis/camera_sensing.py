"""Camera sensing against direct sensing, in-process: what pixel discretisation changes.

A camera trial is the in-process loop of `World.run` with the reading of each shepherd taken
from its rendered camera image (`shepherd_sim.camera`) by the robot-side classifier
(`shepherd_controller.image_classifier`), exactly what `shepherd run --sensing camera` does
through the node graph. With one pixel per sensor cone (the sim's default camera) it is the
direct trial bit for bit. With a camera like the e-puck's (many pixels in the cone, the
classifier's pixel vote instead of the nearest object) it differs; `compare` runs both on
the same seeds and reports success, the paired difference and how often the readings agree.

    python -m shepherd_evolution.analysis.camera_sensing --trials 100 --jobs 2 \
        --out results/camera_sensing
"""
from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import csv
import json
import math
from pathlib import Path
import sys

import numpy as np

# Cameras compared with direct sensing: name -> (what it is, width px, fov rad); None = the
# sim's default camera (one pixel per sensor cone).
CAMERAS = {
    'cone_pixel': ('one pixel per sensor cone (the sim default: bit-identical)', None, None),
    'epuck64': ('e-puck camera at width 64 over 0.656 rad (fx 941 px at 640): 20 columns in '
                'the cone', 64, 0.656),
    'webots52': ("Webots' e-puck camera, 52 px over 0.84 rad: 12 columns in the cone", 52, 0.84),
}


def cone_crop(width: int, fov: float, half_angle: float) -> dict:
    """Return the CameraConfig keywords of the columns of a camera that lie in the cone.

    The other columns never change a reading, so rendering only these is the same trial,
    faster: k columns of the same angular width fov / width, centred on the heading.
    """
    step = fov / width
    angles = ((width - 1) / 2.0 - np.arange(width)) * step
    k = int(np.count_nonzero(np.abs(angles) <= half_angle)) or 1
    return {'width': k, 'fov': k * step}


def camera_trial(scenario, seed: int, controller, camera_config, classifier_config=None):
    """Run one camera-sensing trial: (TrialOutcome, ticks whose reading equals the direct one)."""
    from shepherd_controller.image_classifier import Classifier, matching_sim
    from shepherd_sim.camera import Camera
    from shepherd_sim.controller_table import as_table
    from shepherd_sim.world import World
    world = World(scenario, seed)
    camera = Camera(scenario, camera_config)
    classifier = Classifier(classifier_config or matching_sim(camera_config, scenario))
    table = as_table(controller, scenario.sensor_states)
    agree = 0
    while not world.done:
        readings = classifier.readings(camera.render_world(world))
        agree += int(np.count_nonzero(readings == world.readings()))
        world.step(table[readings])
    return world.outcome(), agree / (world.ticks * world.n_shepherds)


def _one(job):
    scenario, seed, controller, camera = job
    from shepherd_sim.camera import CameraConfig
    _, width, fov = CAMERAS[camera]
    camera_kw = {} if width is None else cone_crop(width, fov, scenario.world.sensor_half_angle)
    outcome, agree = camera_trial(scenario, seed, controller, CameraConfig(**camera_kw))
    return outcome.success, agree


def sign_test(better: int, worse: int) -> float:
    """Two-sided exact sign test: p of a split at least this uneven if both were equally likely."""
    n = better + worse
    if n == 0:
        return 1.0
    k = min(better, worse)
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n)


def compare(camera: str, trials: int, seed: int = 0, jobs: int = 1, scenario=None,
            controller=None) -> dict:
    """Direct vs camera sensing on the same `trials` seeds: per-trial rows and a summary."""
    from shepherd_sim import paper
    from shepherd_sim.config import ScenarioConfig
    from shepherd_sim.seeding import trial_seeds
    scenario = scenario or ScenarioConfig()
    controller = paper.TABLE1 if controller is None else controller
    seeds = [int(s) for s in trial_seeds(seed, trials)]
    jobs_list = [(scenario, s, controller, camera) for s in seeds]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            rows = list(pool.map(_one, jobs_list))
    else:
        rows = [_one(j) for j in jobs_list]
    # direct sensing: the fast engine, bit-identical to World.run (docs/MODEL.md)
    from shepherd_sim.engines import make_engine
    direct = make_engine('fast', jobs).run(scenario, controller, np.array(seeds)).success
    cam = np.array([r[0] for r in rows])
    rows = [(d, c, a) for d, (c, a) in zip(direct.tolist(), rows)]
    diff = cam - direct
    sd = float(diff.std(ddof=1)) if trials > 1 else 0.0
    half = 1.96 * sd / math.sqrt(trials) if trials > 1 else math.inf
    p = sign_test(int(np.count_nonzero(diff > 0)), int(np.count_nonzero(diff < 0)))
    summary = {
        'camera': camera, 'what': CAMERAS[camera][0], 'trials': trials, 'seed': seed,
        'direct_success_mean': float(direct.mean()), 'camera_success_mean': float(cam.mean()),
        'direct_success_sd': float(direct.std(ddof=1)) if trials > 1 else 0.0,
        'camera_success_sd': float(cam.std(ddof=1)) if trials > 1 else 0.0,
        'paired_difference_mean': float(diff.mean()), 'paired_difference_ci95': half,
        'sign_test_p': p, 'identical_trials': int(np.count_nonzero(diff == 0)),
        'reading_agreement_mean': float(np.mean([r[2] for r in rows])),
    }
    per_trial = [{'seed': s, 'direct_success': r[0], 'camera_success': r[1],
                  'reading_agreement': r[2]} for s, r in zip(seeds, rows)]
    return {'summary': summary, 'trials': per_trial}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--cameras', nargs='+', choices=tuple(CAMERAS),
                        default=['epuck64', 'webots52'])
    parser.add_argument('--trials', type=int, default=100)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--duration', type=float, default=None, help='s (default: 1500)')
    parser.add_argument('--jobs', type=int, default=1)
    parser.add_argument('--out', default=None, help='folder for <camera>.csv and summary.json')
    args = parser.parse_args(argv)
    from shepherd_sim.config import ScenarioConfig
    scenario = ScenarioConfig() if args.duration is None else ScenarioConfig(
        duration=args.duration)
    summaries = []
    for name in args.cameras:
        result = compare(name, args.trials, args.seed, args.jobs, scenario)
        summaries.append(result['summary'])
        print(json.dumps(result['summary']), flush=True)
        if args.out:
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            with open(out / f'{name}.csv', 'w', newline='') as f:
                writer = csv.DictWriter(f, fieldnames=list(result['trials'][0]))
                writer.writeheader()
                writer.writerows(result['trials'])
    if args.out:
        (Path(args.out) / 'summary.json').write_text(json.dumps(summaries, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
