"""The 24-hour tables: one column per local time of day, :class:`AmbientTable` (the
ambient and sky textures, their files and plot), :func:`bake` and the moonlit night."""

from __future__ import annotations

import json
import logging
import math
import time as _time
from dataclasses import dataclass, field
from datetime import date, datetime, time, timedelta
from pathlib import Path
from typing import Any
from zoneinfo import ZoneInfo

import numpy as np

from ..colour import linear_to_srgb
from ..moon import NIGHT_FLOOR, STARLIGHT_LUX
from ..scene.model import Airport
from ..sky import SkyLUT, default_lut, luminance
from ..state import WEATHERS
from ..timeofday import SECONDS_PER_DAY as DAY_S
from .rows import (
    CLOUD_COLOUR_KEEP,
    GROUND_ALBEDO,
    SKY_NIGHT_FLOOR,
    WEATHER_PARAMS,
    WHITE_ELEVATION_DEG,
    _from_u8,
    _to_u8,
    weather_light,
)

log = logging.getLogger(__name__)


def column_times(n: int) -> np.ndarray:
    """Local seconds of day at the centres of the ``n`` columns."""
    return (np.arange(n) + 0.5) * DAY_S / n


def column_unix_times(tz: str, local_date: date, n: int) -> np.ndarray:
    """POSIX seconds (UTC) of each column's local clock time on ``local_date``."""
    if n < 24 or n > 86400:
        raise ValueError(f"columns must be 24..86400, got {n}")
    zone = ZoneInfo(tz)
    midnight = datetime.combine(local_date, time(0, 0))
    secs = column_times(n)

    def unix(s: float) -> float:
        local = (midnight + timedelta(seconds=float(s))).replace(tzinfo=zone)
        return local.timestamp()

    first, last = unix(secs[0]), unix(secs[-1])
    if abs((last - first) - (secs[-1] - secs[0])) < 1e-6:  # no clock change that day
        out: np.ndarray = first + (secs - secs[0])
        return out
    return np.array([unix(s) for s in secs])  # DST day: each column on its own


def day_elevations(lat: float, lon: float, tz: str, local_date: date, n: int) -> np.ndarray:
    """Geometric sun elevation (deg) at each column's local clock time on ``local_date``."""
    from ..sun import elevations_unix

    return elevations_unix(column_unix_times(tz, local_date, n), lat, lon)


@dataclass
class AmbientTable:
    """Ambient (5, N, 3) and sky (2, 5, N, 3) textures, float32 linear RGB."""

    rows: np.ndarray
    sky: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.rows = np.asarray(self.rows, dtype=np.float32)
        self.sky = np.asarray(self.sky, dtype=np.float32)
        n = self.rows.shape[1] if self.rows.ndim == 3 else -1
        if self.rows.shape != (len(WEATHERS), n, 3) or self.sky.shape != (2, len(WEATHERS), n, 3):
            raise ValueError(
                f"ambient rows must be (5, N, 3) and sky (2, 5, N, 3); got "
                f"{self.rows.shape} and {self.sky.shape}"
            )

    @property
    def columns(self) -> int:
        return int(self.rows.shape[1])

    def sample(self, t_local_s: float, row: int) -> np.ndarray:
        """Linear-filtered lookup at local second ``t`` (wraps at midnight), like the GPU."""
        return _sample(self.rows[row], t_local_s)

    def sample_sky(self, t_local_s: float, row: int) -> tuple[np.ndarray, np.ndarray]:
        return _sample(self.sky[0, row], t_local_s), _sample(self.sky[1, row], t_local_s)

    # ---- files ----
    @staticmethod
    def _paths(path_png: Path) -> dict[str, Path]:
        p = Path(path_png)
        stem = p.with_suffix("")
        return {
            "ambient": p,
            "sky": stem.with_name(stem.name + "_sky.png"),
            "json": stem.with_suffix(".json"),
            "plot": stem.with_name(stem.name + "_plot.png"),
        }

    def save(self, path_png: str | Path, plot: bool = True) -> dict[str, Path]:
        """Write the ambient PNG, the sky PNG, the JSON sidecar and (optionally) the plot."""
        from PIL import Image

        from ..outputs import check_file, save_image, temp_path, write_text

        paths = self._paths(Path(path_png))
        for key in ("ambient", "sky", "json") + (("plot",) if plot else ()):
            check_file(paths[key], "ambient output")  # all of them before the first is written
        save_image(paths["ambient"], Image.fromarray(_to_u8(self.rows), "RGB"), "PNG")
        sky = self.sky.reshape(2 * len(WEATHERS), self.columns, 3)
        save_image(paths["sky"], Image.fromarray(_to_u8(sky), "RGB"), "PNG")
        meta = dict(self.meta)
        meta["files"] = {k: v.name for k, v in paths.items() if k != "json"}
        meta["layout"] = {
            "ambient": "rows = weathers " + ",".join(WEATHERS) + "; column j = local time "
            "(j + 0.5) * 86400 / N s; sRGB 8-bit, decode to linear",
            "sky": "rows 0-4 zenith, rows 5-9 horizon (3 deg up), same weathers and columns",
        }
        write_text(paths["json"], json.dumps(meta, indent=2, default=str) + "\n")
        if plot:
            with temp_path(paths["plot"]) as tmp:
                plot_table(self, tmp)
        else:
            paths.pop("plot")
        return paths

    @classmethod
    def load(cls, path_png: str | Path) -> AmbientTable:
        from PIL import Image

        from ..errors import ConfigError

        paths = cls._paths(Path(path_png))
        try:
            with Image.open(paths["ambient"]) as im:
                rows = _from_u8(np.asarray(im.convert("RGB")))
            with Image.open(paths["sky"]) as im:
                sky = _from_u8(np.asarray(im.convert("RGB")))
            n = rows.shape[1]
            meta = json.loads(paths["json"].read_text()) if paths["json"].is_file() else {}
            return cls(rows=rows, sky=sky.reshape(2, len(WEATHERS), n, 3), meta=meta)
        except FileNotFoundError as exc:
            raise ConfigError(f"ambient table {path_png}: {exc.filename} not found") from None
        except (OSError, ValueError) as exc:  # not an image, wrong shape, bad JSON
            raise ConfigError(f"ambient table {path_png}: cannot be read: {exc}") from None

    @classmethod
    def default(cls) -> AmbientTable:
        """The committed bake for the default airport (``assets/ambient/default.png``)."""
        from ..paths import asset_path

        return cls.load(asset_path(DEFAULT_ASSET))


DEFAULT_ASSET = "ambient/default.png"


def _sample(row: np.ndarray, t_local_s: float) -> np.ndarray:
    n = row.shape[0]
    x = (float(t_local_s) % DAY_S) / DAY_S * n - 0.5
    i0 = math.floor(x)
    f = x - i0
    out: np.ndarray = (1.0 - f) * row[i0 % n] + f * row[(i0 + 1) % n]
    return out


def bake(
    airport: Airport,
    local_date: date,
    minutes_per_texel: float = 1.0,
    lut: SkyLUT | None = None,
) -> AmbientTable:
    """The ambient and sky tables for ``airport`` on its local date ``local_date``."""
    if not minutes_per_texel > 0 or (1440.0 / minutes_per_texel) % 1 > 1e-9:
        raise ValueError(f"minutes per texel must divide 1440, got {minutes_per_texel}")
    t0 = _time.perf_counter()
    lut = lut or default_lut()
    n = int(round(1440.0 / minutes_per_texel))
    elev = day_elevations(airport.lat, airport.lon, airport.timezone, local_date, n)
    light = weather_light(lut, elev)
    moon = add_moonlight(light, airport, local_date, n)
    secs = _time.perf_counter() - t0
    meta = {
        "place": {
            "name": airport.name,
            "icao": airport.icao,
            "lat": airport.lat,
            "lon": airport.lon,
            "elevation_m": airport.elevation_m,
        },
        "date": local_date.isoformat(),
        "tz": airport.timezone,
        "columns": n,
        "minutes_per_texel": minutes_per_texel,
        "weathers": list(WEATHERS),
        "model": "simplugin.sky (Rayleigh + Mie + ozone, Hillaire 2020 multiple scattering) "
        "-> simplugin.ambient rows",
        "parameters": {
            "sky": lut.params,
            "weather": WEATHER_PARAMS,
            "ground_albedo": GROUND_ALBEDO,
            "white_elevation_deg": WHITE_ELEVATION_DEG,
            "night_floor": NIGHT_FLOOR.tolist(),
            "sky_night_floor": SKY_NIGHT_FLOOR.tolist(),
            "cloud_colour_keep": CLOUD_COLOUR_KEEP,
        },
        "units": "linear RGB; 1.0 = clear-sky direct beam, sun at the zenith",
        "elevation_deg_min_max": [float(elev.min()), float(elev.max())],
        "moon": {
            "model": "simplugin.moon (astral ephemeris, topocentric; Krisciunas-Schaefer light; "
            "night floor x ((E_star + E_moon) / E_star) ** (1/3))",
            "starlight_lux": STARLIGHT_LUX,
            "max_lux_clear": round(float(moon["lux"].max()), 5),
            "min_phase_angle_deg": round(float(moon["phase_angle_deg"].min()), 2),
        },
        "derive_seconds": round(secs, 4),
        "sky_table_seconds": round(lut.seconds, 3),
    }
    log.info("ambient table for %s %s: %d columns in %.3f s", airport.icao, local_date, n, secs)
    return AmbientTable(
        rows=light["ambient"],
        sky=np.stack([light["zenith"], light["horizon"]]),
        meta=meta,
    )


def moon_transmission() -> list[float]:
    """Share of the clear-air moonlight under each weather row (clear 1, clouds, fog)."""
    return [float(WEATHER_PARAMS[w].get("transmission", 1.0)) for w in WEATHERS]


def add_moonlight(
    light: dict[str, np.ndarray], airport: Airport, local_date: date, n: int
) -> dict[str, np.ndarray]:
    """Add the moonlit night to the rows of :func:`weather_light` in place; returns the
    moon's track (:func:`simplugin.moon.track_unix`).

    The night floors (the starlit night as shown) are scaled by
    :func:`simplugin.moon.night_factor` of each row's moonlight: the ambient by
    ``NIGHT_FLOOR * (f - 1)``, the sky's zenith and horizon by ``SKY_NIGHT_FLOOR * (f - 1)``.
    """
    from ..moon import night_factor, track_unix, weather_moon_lux

    track = track_unix(column_unix_times(airport.timezone, local_date, n), airport.lat, airport.lon)
    extra = night_factor(weather_moon_lux(track["lux"], moon_transmission())) - 1.0  # (5, N)
    light["ambient"] += extra[..., None] * NIGHT_FLOOR
    light["zenith"] += extra[..., None] * SKY_NIGHT_FLOOR
    light["horizon"] += extra[..., None] * SKY_NIGHT_FLOOR
    return track


def plot_table(table: AmbientTable, path: Path) -> Path:
    """A PNG of the 24-hour ambient curves per weather, readable at a glance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = table.columns
    hours = column_times(n) / 3600.0
    fig, axes = plt.subplots(
        3, 1, figsize=(10, 9), sharex=True, gridspec_kw={"height_ratios": [3, 1.2, 1.2]}
    )
    ax = axes[0]
    colours = {"clear": "tab:orange", "overcast": "tab:gray", "rain": "tab:blue",
               "snow": "tab:cyan", "fog": "tab:olive"}  # fmt: skip
    for w, name in enumerate(WEATHERS):
        ax.plot(hours, luminance(table.rows[w]), label=name, color=colours[name], lw=1.8)
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 1.0)
    ax.set_ylabel("ambient luminance (linear, log)")
    m = table.meta
    place = m.get("place", {})
    ax.set_title(
        f"Ambient Ipa over 24 h: {place.get('icao', '')} "
        f"{place.get('lat', 0):.3f}, {place.get('lon', 0):.3f}, {m.get('date', '')} ({m.get('tz', '')})"
    )
    ax.grid(True, which="both", alpha=0.3)
    if place and m.get("date") and m.get("tz"):  # mark the keyframes (sun mode)
        from ..sun import keyframes_for

        ap = Airport(lat=place["lat"], lon=place["lon"], timezone=m["tz"])
        k = keyframes_for(ap, date.fromisoformat(m["date"]))
        for name, t in zip(("t2", "t4", "t6", "t7"), k.as_tuple(), strict=True):
            h = (t % DAY_S) / 3600.0
            ax.axvline(h, color="k", lw=0.7, ls=":")
            ax.text(h + 0.05, 1.2e-3, name, fontsize=8)
    ax.legend(loc="upper right")
    ax2 = axes[1]
    for c, col in enumerate(("red", "green", "blue")):
        rgb = table.rows[0]
        ax2.plot(hours, rgb[:, c] / np.maximum(luminance(rgb), 1e-9), color=col, lw=1.2)
    ax2.set_ylabel("clear: RGB / luminance")
    ax2.set_ylim(0.0, 2.2)
    ax2.grid(True, alpha=0.3)
    ax3 = axes[2]
    strip = np.concatenate([table.rows, table.sky[0], table.sky[1]], axis=0)
    ax3.imshow(
        linear_to_srgb(np.clip(strip / max(float(strip[:5].max()), 1e-6), 0, 1)),
        aspect="auto",
        extent=(0, 24, strip.shape[0], 0),
        interpolation="nearest",
    )
    ax3.set_yticks(np.arange(15) + 0.5)
    ax3.set_yticklabels(
        [f"amb {w}" for w in WEATHERS] + [f"zen {w}" for w in WEATHERS]
        + [f"hor {w}" for w in WEATHERS], fontsize=6
    )  # fmt: skip
    ax3.set_xlabel("local time (h)")
    ax3.set_xticks(range(0, 25, 2))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)
