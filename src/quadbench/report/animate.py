"""3D animation of a run: arms, rotors, thrust vector, reference path and trail (matplotlib).

GIF through Pillow; MP4 through ffmpeg when it is installed (Debian: ``apt-get install
ffmpeg``).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidParameterError, OutputError
from ..layout import R_P, X_PHI, X_PSI, X_THETA, X_X, X_Y, X_Z
from ..store.atomic import publish_file

__all__ = ["animate", "rotation"]


def rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-world rotation R = Rz(ψ) Ry(θ) Rx(φ) (docs/model.md §1, Z-Y-X), shape (3, 3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
                     [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
                     [-st, ct * sf, ct * cf]])


def animate(t: np.ndarray, x: np.ndarray, u: np.ndarray, ref: np.ndarray, path: str | Path, *,
            mass: float, g: float = 9.81, arm: float | None = None, fps: int = 20,
            max_frames: int = 150, title: str = "",
            progress: Callable[[str], None] | None = None) -> Path:
    """Write an animation of a logged run to ``path`` (``.gif`` or ``.mp4``).

    Parameters
    ----------
    t, x, u, ref : ndarray
        Log of a run (``SimResult.t, .x, .u, .ref``): times [s], paper states (n, 12),
        inputs (n, 4), reference rows (n, NREF).
    path : path
        Output file; the suffix picks the format.
    mass, g : float
        Vehicle mass [kg] and gravity [m/s²] (the thrust arrow is U1/(m g) long, in arm units).
    arm : float or None
        Drawn arm length [m] (default: 4 % of the path's extent, so the vehicle is visible).
    fps, max_frames : int
        Frame rate and the most frames (the log is subsampled evenly).
    title : str
        Shown above the plot.
    progress : callable or None
        Called with ``"render: frame i/n"`` as frames are drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    p = Path(path)
    if p.suffix not in (".gif", ".mp4"):
        raise InvalidParameterError(f"cannot animate to {str(p)!r}: use .gif or .mp4")
    if p.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise InvalidParameterError("MP4 needs ffmpeg (apt-get install ffmpeg); or use .gif")
    if not p.parent.is_dir():
        raise InvalidParameterError(f"cannot animate to {str(p)!r}: the folder does not exist")
    if p.is_dir():
        raise InvalidParameterError(f"cannot animate to {str(p)!r}: it is a folder")
    if t.ndim != 1 or t.size < 2:
        raise InvalidParameterError("the run has fewer than two logged steps to animate")
    n = t.size
    if x.shape != (n, 12) or u.shape[0] != n or u.ndim != 2 or u.shape[1] < 1 or \
            ref.ndim != 2 or ref.shape[0] != n or ref.shape[1] < R_P + 3:
        raise InvalidParameterError(f"the run's arrays do not match: t {t.shape}, x {x.shape}, "
                                    f"u {u.shape}, ref {ref.shape}")
    if fps < 1 or max_frames < 2:
        raise InvalidParameterError(f"fps must be >= 1 and frames >= 2, got {fps}, {max_frames}")
    if not (math.isfinite(mass) and mass > 0 and math.isfinite(g)):
        raise InvalidParameterError(f"mass must be > 0 and g finite, got {mass!r}, {g!r}")
    keep = (np.isfinite(t) & np.all(np.isfinite(x), axis=1) & np.all(np.isfinite(u), axis=1)
            & np.all(np.isfinite(ref[:, R_P:R_P + 3]), axis=1))
    if not keep.all():  # a diverged run: draw its finite part
        t, x, u, ref = t[keep], x[keep], u[keep], ref[keep]
        if t.size < 2:
            raise InvalidParameterError("the run has fewer than two finite logged steps")
    idx = np.unique(np.linspace(0, t.size - 1, min(max_frames, t.size)).astype(int))
    pos = x[:, [X_X, X_Y, X_Z]]
    rpos = ref[:, R_P:R_P + 3]
    both = np.vstack([pos, rpos])
    lo, hi = both.min(axis=0), both.max(axis=0)
    span = float(max(np.max(hi - lo), 0.5))
    centre = 0.5 * (lo + hi)
    arm_len = arm if arm is not None else 0.06 * span
    # X configuration: rotors at ±45° in the body frame
    d = arm_len / math.sqrt(2.0)
    rotors_b = np.array([[d, d, 0], [-d, d, 0], [-d, -d, 0], [d, -d, 0]])
    ring = np.stack([np.cos(np.linspace(0, 2 * np.pi, 13)), np.sin(np.linspace(0, 2 * np.pi, 13)),
                     np.zeros(13)], axis=1) * 0.35 * arm_len

    # the temporary file first: a folder that cannot be written fails before any drawing
    try:
        fd, tmp_name = tempfile.mkstemp(dir=p.parent, prefix=f".{p.stem[:64]}.",
                                        suffix=p.suffix)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"cannot write {str(p)!r}: {exc.strerror or exc}") from None
    tmp: str | None = tmp_name
    fig = None
    try:
        fig, draw = _figure(plt, t, x, u, pos, rpos, idx, centre, span, arm_len, rotors_b,
                            ring, mass, g, title, progress)
        anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
        writer = PillowWriter(fps=fps) if p.suffix == ".gif" else FFMpegWriter(fps=fps)
        # written next to the target, then renamed: the file is complete or absent
        anim.save(tmp_name, writer=writer)
        publish_file(tmp_name, p)
        tmp = None
    except OSError as exc:
        raise OutputError(f"cannot write {str(p)!r}: {exc.strerror or exc}") from None
    finally:
        if fig is not None:
            plt.close(fig)
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
    return p


def _figure(plt: Any, t: np.ndarray, x: np.ndarray, u: np.ndarray, pos: np.ndarray,
            rpos: np.ndarray, idx: np.ndarray, centre: np.ndarray, span: float,
            arm_len: float, rotors_b: np.ndarray, ring: np.ndarray, mass: float, g: float,
            title: str, progress: Callable[[str], None] | None) -> tuple[Any, Any]:
    """Build the figure and its per-frame draw function."""
    fig = plt.figure(figsize=(6, 5), dpi=80)
    ax: Any = fig.add_subplot(projection="3d")
    ax.plot(*rpos.T, "--", color="0.6", lw=1, label="reference")
    (trail,) = ax.plot([], [], [], color="tab:blue", lw=1.5, label="trail")
    arms = [ax.plot([], [], [], color="k", lw=2)[0] for _ in range(2)]
    rings = [ax.plot([], [], [], color="tab:red", lw=1)[0] for _ in range(4)]
    (thrust,) = ax.plot([], [], [], color="tab:green", lw=2, label="thrust")
    stamp = ax.text2D(0.02, 0.95, "", transform=ax.transAxes)
    for k, setter in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
        setter(centre[k] - 0.6 * span, centre[k] + 0.6 * span)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7)

    def draw(frame: int) -> list[Any]:
        if progress is not None:
            progress(f"render: frame {frame + 1}/{len(idx)}")
        i = idx[frame]
        c = pos[i]
        rot = rotation(x[i, X_PHI], x[i, X_THETA], x[i, X_PSI])
        tips = c + rotors_b @ rot.T
        for a, (j, k) in zip(arms, ((0, 2), (1, 3)), strict=True):
            a.set_data_3d(*np.stack([tips[j], tips[k]]).T)
        for r_line, tip in zip(rings, tips, strict=True):
            r_line.set_data_3d(*(tip + ring @ rot.T).T)
        tvec = rot[:, 2] * arm_len * 2.0 * float(u[i, 0]) / (mass * g)
        thrust.set_data_3d(*np.stack([c, c + tvec]).T)
        trail.set_data_3d(*pos[: i + 1].T)
        stamp.set_text(f"t = {t[i]:.2f} s")
        return [*arms, *rings, thrust, trail, stamp]

    return fig, draw
