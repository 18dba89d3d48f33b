"""Offscreen rendering to MP4 and GIF (OSMesa on a machine without a screen)."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from cpgjax import render
from cpgjax.errors import InputError

BALL = """<mujoco><worldbody><light pos="0 0 2"/><geom type="plane" size="1 1 .1" rgba=".8 .8 .8 1"/>
<body pos="0 0 .1"><freejoint/><geom type="box" size=".05 .03 .02" rgba="1 0 0 1"/></body></worldbody></mujoco>"""


@pytest.fixture(scope="module")
def frames():
    render.configure_gl()
    import mujoco

    model = mujoco.MjModel.from_xml_string(BALL)
    qpos = np.tile(model.qpos0, (12, 1))
    # Spin the box about z: the tracking camera keeps it centred, so only rotation changes the image.
    angle = np.linspace(0, np.pi / 2, 12)
    qpos[:, 3], qpos[:, 6] = np.cos(angle / 2), np.sin(angle / 2)
    return render.render_frames(model, qpos, 96, 64)


def test_frames_show_the_scene(frames):
    assert frames.shape == (12, 64, 96, 3) and frames.dtype == np.uint8
    red = (frames[..., 0] > 150) & (frames[..., 1] < 80)
    assert red[0].sum() > 20  # the red box is in view
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0  # and it moved


def test_mp4_and_gif(frames, tmp_path):
    render.write_video(frames, tmp_path / "a.gif", fps=10)
    assert (tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"
    render.write_video(frames, tmp_path / "a.mp4", fps=10)
    probe = subprocess.run([shutil.which("ffprobe"), "-v", "error", "-count_frames", "-show_entries", "stream=nb_read_frames,width,height",
                            "-of", "csv=p=0", str(tmp_path / "a.mp4")], capture_output=True, text=True, check=True)
    assert probe.stdout.strip() == "96,64,12"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "a.mp4"]  # no temp files left


def test_unknown_video_format(frames, tmp_path):
    with pytest.raises(InputError, match="must end with .mp4 or .gif"):
        render.write_video(frames, tmp_path / "a.avi", fps=10)
