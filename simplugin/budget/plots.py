"""The frame-budget plot (matplotlib, imported on first use: it is slow to import)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .stats import LOG_COLUMNS, Stats


def plot_frame_log(
    data: np.ndarray,
    budget_ms: float,
    path: str | Path,
    *,
    title: str = "frame budget",
    stats: Stats | None = None,
) -> None:
    """PNG: frame-time timeline with the budget line (overruns in red, render scale on a second
    axis) above a histogram with the budget line, and a verdict in the title."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    col = {name: i for i, name in enumerate(LOG_COLUMNS)}
    counted = data[data[:, col["warmup"]] == 0] if len(data) else data
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6.5), gridspec_kw={"height_ratios": [3, 2]})
    if len(counted):
        t = counted[:, col["t_s"]]
        ms = counted[:, col["frame_ms"]]
        over = counted[:, col["overrun"]] > 0
        ax1.plot(t, ms, lw=0.7, color="tab:blue", label="frame time")
        ax1.scatter(t[over], ms[over], s=6, color="tab:red", zorder=3, label="over budget")
        ax1.axhline(budget_ms, color="black", ls="--", lw=1.2, label=f"budget {budget_ms:.1f} ms")
        ax1.set_xlabel("time (s)")
        ax1.set_ylabel("frame time (ms)")
        ax1.set_ylim(0, max(budget_ms * 1.6, float(np.percentile(ms, 99.5)) * 1.1))
        scale = counted[:, col["scale"]]
        if np.ptp(scale) > 0 or scale[0] != 1.0:
            ax3 = ax1.twinx()
            ax3.plot(t, scale, color="tab:green", lw=1.0, label="render scale")
            ax3.set_ylabel("render scale", color="tab:green")
            ax3.set_ylim(0, 1.05)
        ax1.legend(loc="upper left", fontsize=8)
        hi = max(budget_ms * 2.0, float(np.percentile(ms, 99.5)) * 1.1)
        ax2.hist(np.clip(ms, 0, hi), bins=80, range=(0, hi), color="tab:blue")
        ax2.axvline(budget_ms, color="black", ls="--", lw=1.2)
        ax2.set_xlabel("frame time (ms)")
        ax2.set_ylabel("frames")
    if stats is not None and stats.frames:
        held = stats.p95_ms <= budget_ms
        verdict = "budget HELD" if held else "budget NOT held"
        sub = (
            f"{verdict}: p95 {stats.p95_ms:.2f} ms, p99 {stats.p99_ms:.2f} ms, "
            f"max {stats.max_ms:.1f} ms, overruns {stats.overruns}/{stats.frames} "
            f"({100 * stats.overrun_ratio:.1f} %), {stats.fps:.1f} fps"
        )
        fig.suptitle(f"{title}\n{sub}", fontsize=10, color="darkgreen" if held else "darkred")
    else:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ----------------------------------------------------------------------------- pacing
