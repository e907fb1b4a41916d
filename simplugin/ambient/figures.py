"""The pictures of docs/lighting.md (``simplugin bake-ambient --doc-figures``)."""

from __future__ import annotations

import logging
import math
from datetime import date
from pathlib import Path
from typing import Any

import numpy as np

from ..colour import linear_to_srgb
from ..scene.model import Airport
from ..sky import SkyLUT, default_lut, luminance
from ..state import WEATHERS
from .rows import SKY_NIGHT_FLOOR
from .table import AmbientTable, bake, column_times, day_elevations, plot_table

log = logging.getLogger(__name__)


def _sky_texture_fig1(table: AmbientTable, lut: SkyLUT, elev: np.ndarray, path: Path) -> Path:
    """Paper Fig. 1 analogue: clear-sky colour over 24 h, horizon (bottom) to zenith (top).

    Recomputes the model's radiance for view elevations 0..90 deg (azimuth mean) at the
    table's sun elevations, then interpolates to every column.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sky import SkyModel, SkyParams

    params: dict[str, Any] = {
        k: tuple(v) if isinstance(v, list) else v for k, v in lut.params.items()
    }
    model = SkyModel(SkyParams(**params))
    views_el = np.radians(np.linspace(1.0, 89.0, 45))
    az = (np.arange(12) + 0.5) / 12 * math.pi
    ve, va = np.meshgrid(views_el, az, indexing="ij")
    views = np.stack([np.cos(ve) * np.cos(va), np.sin(ve), np.cos(ve) * np.sin(va)], -1)
    sun_grid = lut.elevation_deg
    rad = model.radiance(sun_grid, views.reshape(-1, 3)).reshape(len(sun_grid), 45, 12, 3)
    rad = rad.mean(axis=2) * math.pi  # (S, V, 3) native units
    # to white-balanced units: the ratio of the table's zenith to the model's native one
    native_zen = model.radiance(np.array([45.0]), np.array([[0.0, 1.0, 0.0]]))[0, 0] * math.pi
    k = lut.zenith_at(45.0) / native_zen
    img = np.empty((45, len(elev), 3))
    for c in range(3):
        for v in range(45):
            img[v, :, c] = np.interp(elev, sun_grid, rad[:, v, c]) * k[c]
    img = img[::-1] + SKY_NIGHT_FLOOR  # zenith at the top
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.4), sharex=True)
    axes[0].imshow(linear_to_srgb(img), aspect="auto", extent=(0, 24, 0, 90))
    axes[0].set_title("Clear-sky colour over 24 h (as the renderer shows it, sRGB)")
    lum = luminance(img)
    peak = lum.max(axis=0, keepdims=True)
    lit = peak > 3.0 * luminance(SKY_NIGHT_FLOOR)  # night columns: as stored
    norm = np.where(lit[..., None], img / np.maximum(peak, 1e-9)[..., None] * 0.6, img)
    axes[1].imshow(linear_to_srgb(np.clip(norm, 0, 1)), aspect="auto", extent=(0, 24, 0, 90))
    axes[1].set_title(
        "the same, each sunlit or twilit column scaled to its brightest point (colour only)"
    )
    for ax in axes:
        ax.set_ylabel("view elevation (deg)")
    axes[1].set_xlabel("local time (h)")
    axes[1].set_xticks(range(0, 25, 2))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def _texture_figure(table: AmbientTable, path: Path) -> Path:
    """The ambient and sky textures as stored (sRGB) and with each row normalised."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 5.6), sharex=True)
    rows = table.rows
    peak = luminance(rows).max(axis=1)[:, None, None]
    panels = [
        (rows, "ambient texture (Fig. 2), as stored: linear -> sRGB"),
        (rows / peak * 0.9, "ambient, each row scaled to its noon (shows the colour)"),
        (
            np.concatenate([table.sky[0], table.sky[1]]),
            "sky texture (Fig. 1 data): zenith rows, then horizon rows, as stored",
        ),
    ]
    for ax, (data, title) in zip(axes, panels, strict=True):
        ax.imshow(
            linear_to_srgb(np.clip(data, 0, 1)),
            aspect="auto",
            extent=(0, 24, data.shape[0], 0),
            interpolation="nearest",
        )
        ax.set_title(title, fontsize=10)
        labels = list(WEATHERS) if data.shape[0] == 5 else (
            [f"zen {w}" for w in WEATHERS] + [f"hor {w}" for w in WEATHERS])  # fmt: skip
        ax.set_yticks(np.arange(len(labels)) + 0.5)
        ax.set_yticklabels(labels, fontsize=7)
    axes[-1].set_xlabel("local time (h)")
    axes[-1].set_xticks(range(0, 25, 2))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def _keyframe_figure(airport: Airport, local_date: date, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sun import SUNRISE_ELEVATION_DEG, T4_T6_ELEVATION_DEG, keyframes_for

    n = 1440
    hours = column_times(n) / 3600.0
    elev = day_elevations(airport.lat, airport.lon, airport.timezone, local_date, n)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})  # fmt: skip
    ax.plot(hours, elev, color="tab:orange", lw=2, label="sun elevation (geometric)")
    ax.axhline(SUNRISE_ELEVATION_DEG, color="k", lw=0.8, ls=":")
    ax.axhline(T4_T6_ELEVATION_DEG, color="k", lw=0.8, ls=":")
    ax.axhline(-6, color="0.6", lw=0.6, ls="--")
    ax.axhline(-12, color="0.6", lw=0.6, ls="--")
    ax.text(0.2, SUNRISE_ELEVATION_DEG + 1, "-0.833 (sunrise/sunset)", fontsize=8)
    ax.text(0.2, T4_T6_ELEVATION_DEG + 1, "+10 (t4, t6)", fontsize=8)
    ax.text(0.2, -5.5, "-6 civil", fontsize=7, color="0.4")
    ax.text(0.2, -11.5, "-12 nautical", fontsize=7, color="0.4")
    styles = {"sun": ("tab:blue", "-"), "paper": ("tab:green", "--")}
    for mode, (col, ls) in styles.items():
        k = keyframes_for(airport, local_date, mode)
        for name, t in zip(("t2", "t4", "t6", "t7"), k.as_tuple(), strict=True):
            ax.axvline(t / 3600.0, color=col, ls=ls, lw=1)
            ax.text(t / 3600.0 + 0.05, elev.max() - (4 if mode == "sun" else 12),
                    f"{name}", color=col, fontsize=8)  # fmt: skip
        w = [1.0 - k.night_weight(s) for s in column_times(n)]
        ax2.plot(hours, w, color=col, ls=ls, lw=1.6, label=f"day weight, keyframes={mode!r}")
    for hh, mm in ((5, 0), (6, 20), (12, 0), (19, 30), (22, 30)):
        for a in (ax, ax2):
            a.axvline(hh + mm / 60, color="tab:red", lw=0.6, alpha=0.6)
        ax2.text(hh + mm / 60 + 0.05, 0.45, f"{hh:02d}:{mm:02d}", color="tab:red", fontsize=7)
    ax.set_ylabel("degrees")
    ax.set_title(f"Keyframes at {airport.icao} on {local_date} ({airport.timezone}); "
                 "red: the paper's figure times")  # fmt: skip
    ax.grid(alpha=0.3)
    ax2.set_ylabel("dayDiff weight (Eq. 6)")
    ax2.set_xlabel("local time (h)")
    ax2.set_xticks(range(0, 25, 2))
    ax2.legend(loc="center right", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def _share_figure(lut: SkyLUT, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = lut.elevation_deg
    sky = luminance(lut.sky(e))
    direct = luminance(lut.direct_horizontal(e))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    up = e >= 1.0
    ax.plot(e[up], sky[up] / (sky[up] + direct[up]), lw=2, label="model (luminance)")
    tab = {2: 0.72, 5: 0.51, 10: 0.33, 20: 0.21, 30: 0.16, 60: 0.11, 90: 0.11}
    ax.plot(list(tab), list(tab.values()), "o", color="k", label="LIGHTING.md s.4 (Ineichen)")
    ax.set_xlabel("sun elevation (deg)")
    ax.set_ylabel("sky share of horizontal light")
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend()
    g90 = luminance(lut.sky(90.0) + lut.direct_horizontal(90.0))
    lux = (sky + direct) / g90 * 1e5
    ax2.semilogy(e, np.maximum(lux, 1e-6), lw=2, label="model, 100 klx = clear zenith sun")
    ax2.semilogy([-0.833, -6.0], [400, 3.4], "o", color="k", label="LIGHTING.md: 400 lx, 3.4 lx")
    ax2.set_xlim(-18, 20)
    ax2.set_ylim(1e-4, 3e4)
    ax2.set_xlabel("sun elevation (deg)")
    ax2.set_ylabel("illuminance (lx, horizontal)")
    ax2.grid(alpha=0.3, which="both")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def doc_figures(outdir: str | Path, airport: Airport | None = None,
                local_date: date | None = None) -> list[Path]:  # fmt: skip
    """Write the pictures of docs/lighting.md into ``outdir``; returns their paths."""
    from ..sun import DEFAULT_DATE

    airport = airport or Airport()
    local_date = local_date or DEFAULT_DATE
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    lut = default_lut()
    table = bake(airport, local_date, 1.0, lut)
    elev = day_elevations(airport.lat, airport.lon, airport.timezone, local_date, table.columns)
    return [
        plot_table(table, out / "ambient_plot.png"),
        _texture_figure(table, out / "ambient_textures.png"),
        _sky_texture_fig1(table, lut, elev, out / "sky_24h.png"),
        _keyframe_figure(airport, local_date, out / "keyframes.png"),
        _share_figure(lut, out / "sky_share.png"),
    ]
