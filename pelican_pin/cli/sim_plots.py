"""The figure of ``pelican-pin simulate --plot``: positions, errors and torques of a run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._extras import require
from .._io import write_figure
from ..sim import SimResult

__all__ = ["plot_run"]


def plot_run(res: SimResult, path: str | Path) -> Path:
    """Positions, errors and torques of a run (one state: batch shape ``()``), written
    atomically to ``path`` (.png, .pdf or .svg)."""
    require("matplotlib", "simulate --plot")
    # A bare Figure renders with Agg and leaves pyplot's global backend and state alone.
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 8))
    axes = fig.subplots(3, 1, sharex=True)
    colours = ("tab:blue", "tab:orange")
    error = res.error
    for j, c in enumerate(colours):
        axes[0].plot(res.t, res.q[:, j], color=c, label=f"q{j + 1}")
        if res.qd is not None and error is not None:
            axes[0].plot(res.t, np.broadcast_to(res.qd, res.q.shape)[:, j], "--", color=c,
                         label=f"qd{j + 1}")  # fmt: skip
            axes[1].plot(res.t, error[:, j], color=c, label=f"q~{j + 1}")
        axes[2].plot(res.t, res.tau[:, j], color=c, label=f"tau{j + 1} applied")
        axes[2].plot(res.t, res.tau_cmd[:, j], ":", color=c, label=f"tau{j + 1} commanded")
    peak = max(float(np.abs(res.tau_cmd).max()), 1e-3)
    for j, c in enumerate(colours):  # draw a limit only where the torque comes near it
        if res.limits.effort[j] < 1.5 * peak:
            for s in (-1, 1):
                axes[2].axhline(s * res.limits.effort[j], color=c, lw=0.8, ls="-.")
    top = 1.1 * max([peak] + [e for e in res.limits.effort if e < 1.5 * peak])
    axes[2].set_ylim(-top, top)
    axes[0].set_ylabel("position [rad]")
    axes[1].set_ylabel("error qd - q [rad]")
    axes[2].set_ylabel("torque [N m]")
    axes[2].set_xlabel("t [s]")
    period = res.meta.get("control_period")
    axes[0].set_title(
        f"{res.controller.split('(')[0]}: {res.method}, {res.face} face, "
        f"saturation {'on' if res.saturation.applied else 'off'}, "
        + ("continuous control" if period is None else f"control every {period:g} s")
    )
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return write_figure(path, fig, dpi=100, what="figure (--plot)")
