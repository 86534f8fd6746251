"""``quadbench animate``: a run drawn in 3D as a GIF or MP4."""

from __future__ import annotations

import argparse
from typing import Any

from ...errors import QuadbenchError, quote

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Draw the animation the flags describe; return the exit status."""
    import shutil
    from pathlib import Path

    from ...errors import printable
    from ...params import P_G, P_M
    from ...report.animate import animate
    from ..progress import Progress, compile_kernels, preflight_output, tasks_for

    # before any work: the suffix as the writer takes it, and a folder that takes files
    out = preflight_output(ns.out, "--out", ns.force, (".gif", ".mp4"))
    if out.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise QuadbenchError("MP4 needs ffmpeg (apt-get install ffmpeg); or use .gif")
    if ns.frames < 2:
        raise QuadbenchError(f"--frames must be >= 2, got {ns.frames}")
    src = Path(ns.run)
    if src.suffix == ".npz":
        from ...store.export import load_run_npz

        run = load_run_npz(src)
        mass, g = run["mass"], run["g"]
        t, x, u, ref = run["t"], run["x"], run["u"], run["ref"]
        title = f"{run['info']['controller']} on {run['info']['scenario']}"
    else:
        from ...sim import prepare, run_setup

        if ns.controller is None:
            raise QuadbenchError(f"{quote(ns.run)} is not a .npz run file; to simulate a "
                                 "scenario, give -c CONTROLLER")
        kw: dict[str, Any] = {}
        if ns.duration is not None:
            kw["duration"] = ns.duration
        if ns.disturbance_scale is not None:
            kw["disturbance_scale"] = ns.disturbance_scale
        setup = prepare(ns.controller, ns.run, log_every=10, **kw)
        compile_kernels(tasks_for([ns.controller], [setup.plant]))
        with Progress("animate") as bar:
            bar.update(description=f"simulate: {ns.controller} on {ns.run}")
            res = run_setup(setup, log_every=10)
        mass, g = float(setup.p_plant[P_M]), float(setup.p_plant[P_G])
        t, x, u, ref = res.t, res.x, res.u, res.ref
        title = f"{res.controller} on {res.scenario}: {res.status}"
    with Progress("animate") as bar:
        bar.update(description="render: frames")
        path = animate(t, x, u, ref, out, mass=mass, g=g, fps=ns.fps, max_frames=ns.frames,
                       title=title, progress=bar)
    print(f"wrote {printable(str(path))}")
    return 0
