"""`shepherd animate FILE.mcap OUT`: a GIF or MP4 of a recorded trial, from its world states.

Reads the `shepherd_msgs/WorldState` messages of the bag (one per second of sim time for
the trails) and draws every `--frame-step` s of sim time (recording/animation.py).
"""
from __future__ import annotations


def add_arguments(parser):
    from ..recording.animation import add_animation_arguments
    parser.add_argument('file', metavar='FILE.mcap', help='a bag recorded by shepherd record')
    parser.add_argument('out', metavar='OUT.gif|OUT.mp4', help='the animation to write')
    parser.add_argument('--topic', default=None, metavar='T',
                        help='the WorldState topic (default: the only one in the bag)')
    parser.add_argument('--title', default=None, help='a title above every frame')
    add_animation_arguments(parser, output=False)
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bar')


def run(args) -> int:
    from ..recording import animation
    opts = animation.AnimationOptions.from_args(args, args.out)
    frames = animation.frames_from_bag(args.file, args.topic)
    count = animation.write(frames, opts.path, frame_step=opts.frame_step, fps=opts.fps,
                            trail=opts.trail, title=args.title, progress=not args.no_progress)
    print(f'animation: {args.out} ({count} frames, {frames[-1].time:g} s of sim time)')
    return 0
