"""The Foxglove layout of the live view, built with the SDK's layout types (foxglove.layouts).

Three panels: the 3D scene (`/scene`, seen from above, in the `world` frame, a 1 m grid;
the sim node's `/markers` listed but hidden, to switch on for a bag opened directly),
a plot of the reading counts per tick over the sim time (`/reading_counts`: Fig. 4 live),
and the trial result (`/trial_result`). The file ships as
`src/shepherd_evolution/config/shepherd_layout.json` (installed to
`share/shepherd_evolution/config/`); `python -m shepherd_evolution.recording.layout FILE`
writes it again, and a test checks that the shipped file is what this module builds.
"""
from __future__ import annotations

from pathlib import Path
import sys

from shepherd_sim import paper

from .live_view import COUNTS_TOPIC, SCENE_TOPIC

SHIPPED = Path('src/shepherd_evolution/config/shepherd_layout.json')
TRIAL_RESULT = '/trial_result'
MARKERS = '/markers'          # the sim node's MarkerArray: off, for bags opened directly


def build():
    """Build the layout as a foxglove.layouts.Layout."""
    import foxglove.layouts as fl
    from matplotlib.colors import to_hex

    from ..analysis.figures import style
    scene = fl.ThreeDeePanel(title='shepherding (live)', config=fl.ThreeDeeConfig(
        follow_tf='world', follow_mode='follow-none',
        camera_state=fl.ThreeDeeCameraState(perspective=False, distance=9.0, phi=0.0,
                                            target=(2.0, 0.0, 0.0), theta_offset=90.0),
        topics={SCENE_TOPIC: fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                MARKERS: fl.BaseRendererRosMarkerTopicSettings(visible=False)},
        layers={'grid': fl.BaseRendererGridLayerSettings(frame_id='world', size=12.0,
                                                         divisions=12.0)}))
    series = [fl.PlotSeries(value=f'{COUNTS_TOPIC}.{name}', label=name.replace('_', ' + '),
                            color=to_hex(colour), enabled=True, show_line=True)
              for name, colour in zip(paper.READING_NAMES, style.READING_COLOURS)]
    counts = fl.PlotPanel(title='shepherds per reading (Fig. 4)', config=fl.PlotConfig(
        paths=series, x_axis_val='custom', time_range='all',
        x_axis_path=fl.PlotXAxisPath(value=f'{COUNTS_TOPIC}.sim_time', enabled=True),
        x_axis_label='sim time (s)', y_axis_label='shepherds', show_legend=True,
        min_y_value=0.0))
    result = fl.RawMessagesPanel(title='trial result', config=fl.RawMessagesConfig(
        topic_path=TRIAL_RESULT, expansion='all'))
    right = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(proportion=2, content=counts), fl.SplitItem(proportion=1, content=result)])
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=3, content=scene), fl.SplitItem(proportion=2, content=right)]))


def layout_json() -> str:
    """Return the layout file's text: the SDK's JSON, indented, with a final newline."""
    import json
    return json.dumps(json.loads(build().to_json()), indent=2) + '\n'


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else SHIPPED
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(layout_json())
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
