"""Video of a rollout with MuJoCo's offscreen renderer.

On a machine without a screen MuJoCo needs an offscreen GL: OSMesa (``libosmesa6``)
on a CPU, EGL on a GPU. :func:`configure_gl` picks OSMesa when nothing is set and
there is no display; it must run before ``mujoco`` is first imported, which is why
the CLI calls it first thing.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from cpgjax._io import atomic_write_bytes
from cpgjax.errors import InputError

SUFFIXES = (".mp4", ".gif")
DEFAULT_FPS = 25.0
DEFAULT_SIZE = (320, 240)  # width, height in pixels


def configure_gl() -> None:
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "osmesa"
    if os.environ.get("MUJOCO_GL") == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def render_frames(model, qpos: np.ndarray, width: int = 480, height: int = 360, distance: float = 0.45,
                  track_body: int = 1) -> np.ndarray:
    """RGB frames (n, height, width, 3) of ``qpos`` samples, a camera following ``track_body``."""
    configure_gl()
    import mujoco

    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = track_body
    camera.distance = distance
    camera.elevation = -25.0
    camera.azimuth = 135.0
    frames = np.empty((len(qpos), height, width, 3), np.uint8)
    renderer = mujoco.Renderer(model, height, width)
    try:
        for k, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera)
            frames[k] = renderer.render()
    finally:
        # Without an explicit close, the GL context is torn down at exit with a ctypes error.
        renderer.close()
    return frames


def write_video(frames: np.ndarray, path: str | Path, fps: float) -> None:
    """Write frames as MP4 (Debian's ffmpeg, H.264) or GIF (Pillow), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)
        atomic_write_bytes(path, buf.getvalue())
        return
    if suffix != ".mp4":
        raise InputError(f"--out must end with .mp4 or .gif, got '{path}'")
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise InputError("writing .mp4 needs ffmpeg (apt-get install ffmpeg), or write a .gif")
    n, h, w, _ = frames.shape
    tmp = path.with_name(f".{path.name}.tmp.mp4")
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}",
           "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(tmp)]
    try:
        proc = subprocess.run(cmd, check=False, input=frames.tobytes(), capture_output=True)
        if proc.returncode != 0:
            raise RuntimeError(f"ffmpeg failed: {proc.stderr.decode(errors='replace').strip()}")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_rollout_video(plant, qpos: np.ndarray, path: str | Path, fps: float = DEFAULT_FPS,
                        width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1], distance: float = 0.3) -> None:
    """Render one start of a rollout (``qpos`` (n, nq), one row per CPG step of ``plant.T``)
    at about ``fps`` frames per second, the camera following the torso, to .mp4 or .gif.

    The frame rate is ``1 / (k * plant.T)`` for the whole number ``k`` of CPG steps per frame
    closest to ``1 / (fps * plant.T)``, so the video plays in real time. ``distance``: camera
    to torso, m.
    """
    if Path(path).suffix.lower() not in SUFFIXES:
        raise InputError(f"video must end with .mp4 or .gif, got '{path}'")
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be > 0, got {fps:g}")
    every = max(1, int(round(1 / (fps * plant.T))))
    frames = render_frames(plant.mj_model, np.asarray(qpos)[::every], width, height, distance, track_body=plant.torso)
    write_video(frames, path, 1 / (every * plant.T))


def render_config(robot, config, seconds: float, path: str | Path, warmup: float | None = None, seed: int = 0,
                  fps: float = DEFAULT_FPS, width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1],
                  drive=None, world: str | None = None) -> dict:
    """`cpgjax render`: one start of the evaluation protocol (``sim.evaluate`` with
    ``n_starts=1``, at the drive command ``drive`` if given, in ``world``, default the
    robot's) rendered to ``path``.
    Returns evaluate's metrics, with ``outputs``."""
    if Path(path).suffix.lower() not in SUFFIXES:
        raise InputError(f"video must end with .mp4 or .gif, got '{path}'")
    configure_gl()
    from cpgjax import sim

    kwargs = {} if warmup is None else {"warmup": warmup}
    result = sim.evaluate(robot, config, seconds, seed=seed, n_starts=1, return_outputs=True, drive=drive, world=world,
                          **kwargs)
    plant = sim.load_plant(robot, float(config.T))
    write_rollout_video(plant, result["outputs"].qpos[0], path, fps, width, height)
    return result
