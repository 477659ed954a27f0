"""Rendering: offscreen PNG and MP4 (``mujoco.Renderer`` + imageio), interactive viewer.

Offscreen rendering needs an OpenGL backend; on a headless Linux machine use
``MUJOCO_GL=egl`` (set automatically by :mod:`zmpmpc.plants.hrp2.sim` when no display is present).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import mujoco
import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.plants.hrp2.sim.env import Hrp2Sim


class RenderError(RuntimeError):
    """No working OpenGL backend, or no display for the viewer."""


def camera(sim: "Hrp2Sim", distance: float = 3.0, azimuth: float = 145.0,
           elevation: float = -12.0, lookat: np.ndarray | None = None) -> mujoco.MjvCamera:
    """A free camera looking at the robot's CoM (default) from ``distance`` m."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    la = sim.com() if lookat is None else np.asarray(lookat, dtype=float)
    cam.lookat[:] = (la[0], la[1], 0.75 if lookat is None else la[2])
    return cam


def _renderer(sim: "Hrp2Sim", width: int, height: int) -> mujoco.Renderer:
    if not (16 <= width <= 1280 and 16 <= height <= 960):
        raise ValueError(f"width={width}, height={height}: must be in [16, 1280] x [16, 960] px")
    try:
        return mujoco.Renderer(sim.model, height=height, width=width)
    except Exception as exc:
        raise RenderError(
            f"offscreen rendering failed ({exc}); set MUJOCO_GL=egl (or osmesa) on a headless machine"
        ) from exc


def frame(sim: "Hrp2Sim", width: int = 640, height: int = 480,
          cam: mujoco.MjvCamera | str | None = None, renderer: mujoco.Renderer | None = None) -> np.ndarray:
    """One RGB image (height, width, 3) uint8 of the current state."""
    r = renderer or _renderer(sim, width, height)
    r.update_scene(sim.data, camera=cam if cam is not None else camera(sim))
    img = r.render().copy()
    if renderer is None:
        r.close()
    return img


def render_png(sim: "Hrp2Sim", path: str | os.PathLike[str], width: int = 640, height: int = 480,
               cam: mujoco.MjvCamera | str | None = None) -> Path:
    """Write the current state to a PNG file; return its path."""
    import imageio.v3 as iio

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out, frame(sim, width, height, cam))
    return out


def record_mp4(sim: "Hrp2Sim", path: str | os.PathLike[str], seconds: float, fps: int = 30,
               width: int = 640, height: int = 480,
               controller: Callable[["Hrp2Sim"], None] | None = None,
               follow: bool = True) -> Path:
    """Simulate ``seconds`` (calling ``controller(sim)`` before every physics step) and write
    an MP4 at ``fps`` frames per second of simulated time; return its path."""
    import imageio.v2 as iio2

    if seconds <= 0:
        raise ValueError(f"seconds={seconds!r}: must be > 0")
    if not (1 <= fps <= 120):
        raise ValueError(f"fps={fps!r}: must be in [1, 120]")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    r = _renderer(sim, width, height)
    steps_per_frame = max(1, int(round(1.0 / (fps * sim.dt))))
    n_frames = int(round(seconds * fps))
    cam = camera(sim)
    try:
        with iio2.get_writer(out, fps=fps, codec="libx264", quality=7, macro_block_size=8) as w:
            for _ in range(n_frames):
                for _ in range(steps_per_frame):
                    if controller is not None:
                        controller(sim)
                    sim.step()
                if follow:
                    c = sim.com()
                    cam.lookat[:2] = c[:2]
                w.append_data(frame(sim, width, height, cam, renderer=r))
    finally:
        r.close()
    return out


def gl_works(width: int = 32, height: int = 32) -> bool:
    """True if an offscreen OpenGL context can be made (for tests to skip cleanly)."""
    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        r = mujoco.Renderer(m, height=height, width=width)
        r.update_scene(mujoco.MjData(m))
        r.render()
        r.close()
        return True
    except Exception:
        return False


def view(sim: "Hrp2Sim", seconds: float | None = None,
         controller: Callable[["Hrp2Sim"], None] | None = None) -> None:
    """Interactive viewer (needs a display), stepping in real time until closed or ``seconds``."""
    import time

    if os.name == "posix" and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY") \
            and os.uname().sysname != "Darwin":
        raise RenderError("no display (DISPLAY unset): use 'zmpmpc sim render' for PNG/MP4 instead")
    import mujoco.viewer

    try:
        v = mujoco.viewer.launch_passive(sim.model, sim.data)
    except Exception as exc:
        raise RenderError(f"cannot open the MuJoCo viewer: {exc}") from exc
    t0 = time.perf_counter()
    with v:
        while v.is_running() and (seconds is None or sim.time < seconds):
            if controller is not None:
                controller(sim)
            sim.step()
            v.sync()
            lag = sim.time - (time.perf_counter() - t0)
            if lag > 0:
                time.sleep(lag)
