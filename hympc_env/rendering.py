"""Matplotlib 3D frames of a :class:`~hympc_env.envs.swinging_gate.SwingingGateEnv`.

:func:`render_frame` returns the current state of the (unwrapped) env as an RGB ``uint8``
array of shape ``(480, 640, 3)`` (``FRAME_HEIGHT_PX`` x ``FRAME_WIDTH_PX``). Each frame shows:

* the drone at ``env.drone_state[:3]`` as a cross of two arms (body x and body y axes, each reaching
  ``cfg.arm_length_m`` from the centre to a rotor on both sides), rotated by the drone's
  quaternion ``env.drone_state[6:10]`` (w, x, y, z; body to world), plus a short thrust axis
  (body z);
* the path the drone has flown so far (``env.history["drone"]``);
* every gate opening as a closed rectangle (:func:`hympc_env.gate_models.opening_corners`,
  the gate's own width and height axes), the gate still to be passed highlighted, and the
  pendulum arm from each pivot to its gate centre (gates with a pivot);
* the MPC's planned drone trajectory of the last step (``env.planned_states[:, :3]``), if any;
* the predicted path of the next gate's centre (``env.gate_prediction()[:, :3]``) while a gate
  is still ahead;
* the MPC's terminal target ``env.target_state()[:3]``;
* a title with the env time (s), the last decision ``lambda`` and ``t_p`` (s; ``nan`` before the
  first step) and the next gate's index.

Everything is drawn in the world frame of the env (x forward towards the gates, y left, z up),
in metres, with equal scale on all axes. The axis limits are fixed by the scene (x from the
drone's start - 1 m to the last pivot + ``target_behind_gate_m`` + 1 m, y in [-3, 3], z in
[0, 5]) so consecutive frames make a steady video; the camera looks from behind the start and
to the drone's right.

One matplotlib ``Figure`` (Agg canvas, no pyplot state) is cached per env in
``env._render_cache``. The static part (box, grid, ticks, labels, legend) is rendered once;
each frame restores it and draws only the moving artists on top (blitting, a few ms per
frame), in a fixed order (ground cues, gates, paths, drone last) rather than sorted by depth.
:func:`close` releases the figure. Matplotlib is imported lazily, so the env works without it
until a frame is requested.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.gate_models import opening_corners

FRAME_WIDTH_PX = 640
FRAME_HEIGHT_PX = 480
_DPI = 100
_CACHE_ATTR = "_render_cache"

# Camera: elevation and azimuth in degrees (azimuth -140 looks from -x, -y: behind and right).
_VIEW_ELEV_DEG = 25.0
_VIEW_AZIM_DEG = -140.0
_Y_LIMITS_M = (-3.0, 3.0)
_Z_LIMITS_M = (0.0, 5.0)
_ZOOM = 1.1

_COLORS = {
    "drone": "#d62728",
    "path": "#7f7f7f",
    "plan": "#1f77b4",
    "gate_next": "#2ca02c",
    "gate": "#9a9a9a",
    "arm": "#555555",
    "prediction": "#ff7f0e",
    "target": "#9467bd",
    "shadow": "#c8c8c8",
}


class _RenderCache:
    """The figure, canvas, 3D axes and the artists of one env, kept between frames.

    The axes (limits, ticks, labels, legend, camera) are set up once and rendered once into a
    background image; a frame restores that image, moves the data of the (animated) artists and
    draws only them (blitting), which is about ten times faster than a full redraw.
    """

    def __init__(self, env: Any) -> None:
        Figure, FigureCanvasAgg = _import_matplotlib()
        cfg = env.cfg
        self.figure = Figure(figsize=(FRAME_WIDTH_PX / _DPI, FRAME_HEIGHT_PX / _DPI), dpi=_DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        ax = self.figure.add_axes((0.0, 0.01, 1.0, 0.93), projection="3d")
        self.axes = ax
        empty: list[float] = []

        def line(**kwargs: Any) -> Any:
            return ax.plot(empty, empty, empty, **kwargs)[0]

        self.gate_lines = [line(lw=1.5) for _ in range(cfg.n_gates)]
        self.arm_lines = [line(color=_COLORS["arm"], lw=1.0) for _ in range(cfg.n_gates)]
        self.pivots = line(ls="none", marker="o", ms=3, color=_COLORS["arm"])
        self.prediction = line(color=_COLORS["prediction"], lw=1.5, ls="--", label="gate prediction")
        self.path = line(color=_COLORS["path"], lw=1.2, label="flown path")
        self.plan = line(color=_COLORS["plan"], lw=1.5, label="MPC plan")
        self.target = line(ls="none", marker="x", ms=7, mew=2, color=_COLORS["target"], label="target")
        self.drone = [line(color=_COLORS["drone"], lw=2.5) for _ in range(2)]
        self.drone.append(line(color=_COLORS["drone"], lw=1.2))
        # Depth cues: the drone's drop line and the flown path's shadow on the ground z = 0.
        self.drop = line(color=_COLORS["drone"], lw=0.8, ls=":")
        self.shadow = line(color=_COLORS["shadow"], lw=1.0)
        self.drone[0].set_label("drone")
        # Legend proxies for the gate colours (the gate lines change colour between frames).
        line(color=_COLORS["gate_next"], lw=2.5, label="next gate")
        if cfg.n_gates > 1:
            line(color=_COLORS["gate"], lw=1.5, label="other gates")
        self.title = self.figure.text(0.5, 0.975, "", ha="center", va="top", fontsize=10)
        # Drawn in this order on top of the background (ground cues first, the drone last).
        self.animated = [
            self.shadow,
            self.drop,
            self.pivots,
            *self.arm_lines,
            *self.gate_lines,
            self.prediction,
            self.path,
            self.plan,
            self.target,
            *self.drone,
        ]

        ax.view_init(elev=_VIEW_ELEV_DEG, azim=_VIEW_AZIM_DEG)
        ax.set_xlabel("x [m]", labelpad=-4, fontsize=8)
        ax.set_ylabel("y [m]", labelpad=-4, fontsize=8)
        ax.zaxis.set_rotate_label(False)
        ax.set_zlabel("z [m]", labelpad=-4, fontsize=8, rotation=90)
        ax.tick_params(labelsize=7, pad=-2)
        ax.legend(loc="upper left", fontsize=7, frameon=False)
        # After the legend copied their styles: keep these out of the background image.
        for artist in [*self.animated, self.title]:
            artist.set_animated(True)
        self.limits: Any = None
        self.background: Any = None

    def draw(self) -> np.ndarray:
        """Composite the frame: background (rendered on first use) plus the animated artists."""
        canvas = self.canvas
        if self.background is None:
            canvas.draw()
            self.background = canvas.copy_from_bbox(self.figure.bbox)
        else:
            canvas.restore_region(self.background)
        for artist in self.animated:
            self.axes.draw_artist(artist)
        self.figure.draw_artist(self.title)
        return np.array(np.asarray(canvas.buffer_rgba())[..., :3], dtype=np.uint8)

    def set_limits(self, limits: Any) -> None:
        if limits == self.limits:
            return
        (x0, x1), (y0, y1), (z0, z1) = limits
        ax = self.axes
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_zlim(z0, z1)
        ax.set_yticks(np.arange(np.ceil(y0 / 2) * 2, y1 + 1e-9, 2.0))
        ax.set_box_aspect((x1 - x0, y1 - y0, z1 - z0), zoom=_ZOOM)
        self.limits = limits
        self.background = None


def _import_matplotlib() -> tuple[Any, Any]:
    try:
        # The Agg canvas is attached to the figure directly: no pyplot, no global backend switch.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("rendering the swinging-gate env needs matplotlib: pip install matplotlib") from exc
    return Figure, FigureCanvasAgg


def _get_cache(env: Any) -> _RenderCache:
    cache = getattr(env, _CACHE_ATTR, None)
    if cache is None:
        cache = _RenderCache(env)
        setattr(env, _CACHE_ATTR, cache)
    return cache


def scene_limits(env: Any) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Fixed (x, y, z) axis limits (m) of the env's scene."""
    cfg = env.cfg
    start = getattr(env, "_start", None)
    start_x = float(cfg.drone_start_m[0] if start is None else start[0])
    last_pivot_x = float(cfg.max_last_pivot_x_m)
    x_limits = (start_x - 1.0, last_pivot_x + cfg.target_behind_gate_m + 1.0)
    return x_limits, _Y_LIMITS_M, _Z_LIMITS_M


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a quaternion (w, x, y, z) (normalised here), body to world."""
    q = np.asarray(q, dtype=np.float64)
    norm = float(np.linalg.norm(q))
    w, x, y, z = q / norm if norm > 0 and math.isfinite(norm) else (1.0, 0.0, 0.0, 0.0)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def drone_segments(state: np.ndarray, arm_length_m: float) -> np.ndarray:
    """World endpoints (3, 2, 3) of the drone's two arms and its thrust axis."""
    position = np.asarray(state[:3], dtype=np.float64)
    rotation = quaternion_to_matrix(state[6:10])
    body_x, body_y, body_z = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    arm = arm_length_m
    return np.array(
        [
            [position - arm * body_x, position + arm * body_x],
            [position - arm * body_y, position + arm * body_y],
            [position, position + 0.8 * arm * body_z],
        ]
    )


def _set_line(artist: Any, points: np.ndarray | None) -> None:
    if points is None or len(points) == 0:
        artist.set_visible(False)
        return
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    artist.set_data_3d(points[:, 0], points[:, 1], points[:, 2])
    artist.set_visible(True)


def _title(env: Any) -> str:
    lam, t_p = env.last_decision
    n_gates = env.cfg.n_gates
    gate = f"gate {env.gate_index + 1}/{n_gates}" if env.gate_index < n_gates else "all gates crossed"
    return f"t = {env.time_s:4.2f} s    lambda = {lam:.2f}    t_p = {t_p:.2f} s    {gate}"


def render_frame(env: Any) -> np.ndarray:
    """RGB ``uint8`` frame (480, 640, 3) of the env's current state (see the module docstring)."""
    env = getattr(env, "unwrapped", env)
    if getattr(env, "_drone", None) is None:
        raise RuntimeError("call reset() before rendering")
    cfg = env.cfg
    cache = _get_cache(env)
    cache.set_limits(scene_limits(env))

    gates = env.gate_states()
    mounts = [g.model.mount_m for g in env.gates]
    for i, (gate, mount) in enumerate(zip(gates, mounts, strict=True)):
        is_next = i == env.gate_index
        _set_line(cache.gate_lines[i], opening_corners(gate, cfg.gate_width_m, cfg.gate_height_m))
        cache.gate_lines[i].set_color(_COLORS["gate_next" if is_next else "gate"])
        cache.gate_lines[i].set_linewidth(2.5 if is_next else 1.5)
        _set_line(cache.arm_lines[i], None if mount is None else np.array([mount, gate[:3]]))
    pivots = [m for m in mounts if m is not None]
    _set_line(cache.pivots, np.array(pivots) if pivots else None)

    prediction = None
    if env.gate_index < cfg.n_gates:
        prediction = np.asarray(env.gate_prediction())[:, :3]
    _set_line(cache.prediction, prediction)
    path = np.asarray(env.history["drone"])[:, :3]
    _set_line(cache.path, path)
    _set_line(cache.shadow, path * np.array([1.0, 1.0, 0.0]) + np.array([0.0, 0.0, cache.limits[2][0]]))
    drone = np.asarray(env.drone_state[:3], dtype=np.float64)
    _set_line(cache.drop, np.array([drone, [drone[0], drone[1], cache.limits[2][0]]]))
    plan = env.planned_states
    _set_line(cache.plan, None if plan is None else plan[:, :3])
    _set_line(cache.target, np.asarray(env.target_state())[:3])
    for artist, segment in zip(cache.drone, drone_segments(env.drone_state, cfg.arm_length_m), strict=True):
        _set_line(artist, segment)
    cache.title.set_text(_title(env))

    return cache.draw()


def close(env: Any) -> None:
    """Release the env's cached figure; safe when nothing was rendered and when called twice."""
    env = getattr(env, "unwrapped", env)
    cache = env.__dict__.pop(_CACHE_ATTR, None) if hasattr(env, "__dict__") else None
    if cache is not None:
        cache.figure.clear()


__all__ = ["FRAME_HEIGHT_PX", "FRAME_WIDTH_PX", "close", "render_frame", "scene_limits"]


def write_video(frames: list[np.ndarray], path: str | Path, fps: int) -> Path:
    """Write RGB frames (H, W, 3) uint8 as ``.gif`` (Pillow) or ``.mp4`` (imageio with its
    ffmpeg plugin: ``pip install 'hympc[video]'``) at ``fps`` frames per second."""
    path = Path(path)
    if not frames:
        raise ValueError("no frames to write")
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [
            Image.fromarray(np.asarray(f, dtype=np.uint8)).convert("P", palette=Image.ADAPTIVE)
            for f in frames
        ]
        images[0].save(
            path,
            save_all=True,
            append_images=images[1:],
            duration=int(round(1000 / fps)),
            loop=0,
            optimize=False,
        )
        return path
    if path.suffix.lower() != ".mp4":
        raise ValueError(f"video {path}: use a .gif or .mp4 file name")
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise ImportError(
            "writing .mp4 needs imageio and imageio-ffmpeg: pip install 'hympc[video]'"
        ) from None
    with imageio.get_writer(str(path), fps=fps, macro_block_size=1) as writer:
        for frame in frames:
            writer.append_data(np.asarray(frame, dtype=np.uint8))
    return path
