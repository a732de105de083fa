"""The report's view section: a 3D snapshot and a camera frame drawn from a run's bag."""

import io

from ampsphere_bag.writer import BagWriter
from ampsphere_bringup.paper.series import Run
from ampsphere_bringup.paper.view import ALL_EXPERIMENTS, analyse_view, VIEW_RUNS
import numpy as np
from PIL import Image

T0 = 5_000_000_000


def test_view_section_draws_the_run(tmp_path):
    """If the snapshot or the camera frame were missing or blank, then this fails."""
    bag = tmp_path / 'run'
    with BagWriter(str(bag)) as writer:
        writer.add_topic('/ampsphere/state', 'ampsphere_msgs/msg/RobotState')
        for i in range(201):
            t = T0 + i * 50_000_000
            writer.write_object('/ampsphere/state', {
                'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9},
                           'frame_id': 'ampsphere/odom'},
                'x': -8.0 + 0.02 * i, 'z': 0.1, 'alpha_s': 0.02 * i / 0.175, 'theta': 0.3,
                'medium': 1 if i < 120 else 2, 'speed': 0.4 if 100 <= i <= 150 else 0.1}, t)
    section = analyse_view({VIEW_RUNS[0].name: Run(str(bag))})
    assert section.label == 'View' and len(section.figures) == 2
    images = [np.asarray(Image.open(io.BytesIO(png)).convert('RGB'))
              for _, png in section.figures]
    assert images[1].shape == (240, 320, 3)
    top, bottom = images[1][:60].astype(int), images[1][-60:].astype(int)
    assert (top[..., 2] - top[..., 0]).mean() > 60  # sky above the horizon
    assert bottom.mean() < top.mean()  # water below it, darker
    assert images[0].std() > 10  # a picture, not a blank canvas
    assert 't = 6.0 s' in section.text  # at the landing: the first sample on the shore
    assert 'beach' in section.text
    assert ALL_EXPERIMENTS[-1].label == 'View'
    assert VIEW_RUNS[0].name in {r.name for e in ALL_EXPERIMENTS[:-1] for r in e.runs}
