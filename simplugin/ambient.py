"""The 24-hour ambient texture (paper Fig. 2) and sky texture (Fig. 1), per weather.

Everything comes from the clear-sky table of :mod:`simplugin.sky` (light versus sun
*geometric* elevation) and the sun's elevation over the local day:

    column j  <->  local time (j + 0.5) * 86400 / N  ->  UTC  ->  elevation e_j
    Ipa[w, j] = ambient_w(e_j),  sky[:, w, j] = zenith_w(e_j), horizon_w(e_j)

Because the sky light depends only on the sun's elevation, a new date or place needs
only the new elevation curve (the NOAA formulas vectorised, :func:`simplugin.sun.
elevations_unix`) and a table lookup: about 2 ms for 1440 columns. The sky model itself
(seconds) runs once per set of sky parameters and is committed as
``assets/ambient/sky_lut.json``. :class:`AmbientProvider` derives a new date's table on
a worker thread and never blocks the caller.

Ambient for the ground (the paper's "modified for the ground"):

* clear: the light an *average* surface receives (the mean over all orientations of
  the irradiance: half the sky's mean radiance times pi, half the light reflected by
  the ground of albedo 0.2 under the global light), then white-balanced by one gain
  per channel so that the ambient with the sun at 60 deg is neutral (the eye adapted to
  daylight shadows). This gives noon white (chroma < 0.06), sunrise and sunset warm
  (R > G > B: the horizon glow and the reddened sun on the surroundings), the purple
  light of civil twilight, and darkness by -12 deg.
* overcast: the global light times a cloud transmission of 0.25 (neutral, 20-25 klx at
  noon), under a CIE overcast sky (zenith three times the horizon).
* rain: as overcast with a transmission of 0.12, slightly cool (wet, dark clouds).
* snow: overcast (0.25) on snow of albedo 0.8: ground and cloud base reflect light
  back and forth (times 1 / (1 - 0.8 * 0.5)) and the snow lights every surface from
  below: the brightest row.
* fog: a radiation-fog layer passes most light as diffuse light (0.45), neutral and
  uniform: zenith and horizon are the same colour ("flat").

A night floor :data:`NIGHT_FLOOR` (luminance 0.002, slightly blue; FlightGear uses
0.1) is added to every row, so night is dark but not pure black; the sky texture has
its own floor :data:`SKY_NIGHT_FLOOR`. The floors are the starlit night as shown; the
moon scales them by its light (:func:`add_moonlight`, :mod:`simplugin.moon`): a full
moon high in a clear sky makes the night about 6x brighter on screen.

Files: ``NAME.png`` (ambient, N x 5, sRGB 8-bit, one row per weather in the order of
:data:`simplugin.state.WEATHERS`), ``NAME_sky.png`` (N x 10: rows 0-4 zenith, 5-9
horizon), ``NAME.json`` (place, date, model, parameters) and ``NAME_plot.png``.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time as _time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import date, datetime, time, timedelta
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np

from .colour import linear_to_srgb, linear_to_u8, u8_to_linear
from .moon import NIGHT_FLOOR, STARLIGHT_LUX
from .scene.model import Airport
from .sky import SkyLUT, default_lut, luminance
from .state import WEATHERS
from .timeofday import SECONDS_PER_DAY as DAY_S

log = logging.getLogger(__name__)

SKY_NIGHT_FLOOR = np.array([0.0012, 0.0014, 0.0022])
GROUND_ALBEDO = 0.2
WHITE_ELEVATION_DEG = 60.0
CIE_OVERCAST_HORIZON = (1.0 + 2.0 * math.sin(math.radians(3.0))) / 3.0  # L(3 deg) / L_z
CIE_OVERCAST_MEAN = 9.0 / 7.0 * (2.0 / 3.0)  # pi * mean radiance / E for the CIE sky

#: Physical parameters of the weather rows (documented in the module docstring).
WEATHER_PARAMS: dict[str, dict] = {
    "clear": {"ground_albedo": GROUND_ALBEDO},
    "overcast": {"transmission": 0.25, "ground_albedo": GROUND_ALBEDO, "tint": (1.0, 1.0, 1.0)},
    "rain": {"transmission": 0.12, "ground_albedo": 0.12, "tint": (0.98, 1.0, 1.03)},
    "snow": {
        "transmission": 0.25,
        "ground_albedo": 0.8,
        "cloud_albedo": 0.5,
        "tint": (1.0, 1.0, 1.02),
    },
    "fog": {"transmission": 0.45, "ground_albedo": GROUND_ALBEDO, "tint": (1.0, 1.0, 1.0)},
}
#: How much of the clear-sky colour survives under a cloud deck (twilight tint).
CLOUD_COLOUR_KEEP = 0.25


# --------------------------------------------------------------------------- colour


def _to_u8(lin: np.ndarray) -> np.ndarray:
    return linear_to_u8(lin)


def _from_u8(img: np.ndarray) -> np.ndarray:
    return u8_to_linear(img).astype(np.float32)


def chroma(rgb: np.ndarray) -> np.ndarray:
    """(max - min) / max over the last axis: 0 for grey, 1 for a pure primary."""
    rgb = np.asarray(rgb, dtype=np.float64)
    mx = rgb.max(axis=-1)
    return (mx - rgb.min(axis=-1)) / np.maximum(mx, 1e-12)


# --------------------------------------------------------------------------- the rows


def _neutralise(rgb: np.ndarray, keep: float) -> np.ndarray:
    lum = luminance(rgb)[..., None]
    return lum + keep * (rgb - lum)


def clear_white_balance(lut: SkyLUT) -> np.ndarray:
    """Per-channel gains that make the clear ambient at 60 deg neutral."""
    a = _clear_raw(lut, np.array([WHITE_ELEVATION_DEG]))[0]
    return luminance(a) / a


def _clear_raw(lut: SkyLUT, e: np.ndarray) -> np.ndarray:
    glob = lut.sky(e) + lut.direct_horizontal(e)
    return 0.5 * (lut.sky_mean_at(e) + GROUND_ALBEDO * glob)


def weather_light(lut: SkyLUT, elevation_deg: np.ndarray) -> dict[str, np.ndarray]:
    """Ambient, zenith and horizon (linear, (5, M, 3) each) at geometric elevations."""
    e = np.atleast_1d(np.asarray(elevation_deg, dtype=np.float64))
    wb = clear_white_balance(lut)
    glob_clear = lut.sky(e) + lut.direct_horizontal(e)  # white-balanced to daylight
    amb = np.zeros((len(WEATHERS), len(e), 3))
    zen = np.zeros_like(amb)
    hor = np.zeros_like(amb)
    for w, name in enumerate(WEATHERS):
        par = WEATHER_PARAMS[name]
        if name == "clear":
            amb[w] = _clear_raw(lut, e) * wb
            zen[w] = lut.zenith_at(e)
            hor[w] = lut.horizon_at(e)
            continue
        keep = 0.0 if name == "fog" else CLOUD_COLOUR_KEEP  # fog: grey at every hour
        under = _neutralise(glob_clear, keep) * par["transmission"]
        under = under * np.asarray(par["tint"])
        if name == "snow":
            under = under / (1.0 - par["ground_albedo"] * par["cloud_albedo"])
        rho = par["ground_albedo"]
        if name == "fog":  # uniform luminous fog: pi L = E everywhere
            amb[w] = 0.5 * (under + rho * under)
            zen[w] = under
            hor[w] = under
        else:  # CIE overcast sky
            amb[w] = 0.5 * (CIE_OVERCAST_MEAN * under + rho * under)
            zen[w] = under * 9.0 / 7.0
            hor[w] = under * 9.0 / 7.0 * CIE_OVERCAST_HORIZON
    return {
        "ambient": amb + NIGHT_FLOOR,
        "zenith": zen + SKY_NIGHT_FLOOR,
        "horizon": hor + SKY_NIGHT_FLOOR,
    }


# --------------------------------------------------------------------------- the day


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
        return first + (secs - secs[0])
    return np.array([unix(s) for s in secs])  # DST day: each column on its own


def day_elevations(lat: float, lon: float, tz: str, local_date: date, n: int) -> np.ndarray:
    """Geometric sun elevation (deg) at each column's local clock time on ``local_date``."""
    from .sun import elevations_unix

    return elevations_unix(column_unix_times(tz, local_date, n), lat, lon)


@dataclass
class AmbientTable:
    """Ambient (5, N, 3) and sky (2, 5, N, 3) textures, float32 linear RGB."""

    rows: np.ndarray
    sky: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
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

        from .outputs import check_file, save_image, temp_path, write_text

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

        from .errors import ConfigError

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
        from .paths import asset_path

        return cls.load(asset_path(DEFAULT_ASSET))


DEFAULT_ASSET = "ambient/default.png"


def _sample(row: np.ndarray, t_local_s: float) -> np.ndarray:
    n = row.shape[0]
    x = (float(t_local_s) % DAY_S) / DAY_S * n - 0.5
    i0 = math.floor(x)
    f = x - i0
    return (1.0 - f) * row[i0 % n] + f * row[(i0 + 1) % n]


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


def add_moonlight(light: dict, airport: Airport, local_date: date, n: int) -> dict:
    """Add the moonlit night to the rows of :func:`weather_light` in place; returns the
    moon's track (:func:`simplugin.moon.track_unix`).

    The night floors (the starlit night as shown) are scaled by
    :func:`simplugin.moon.night_factor` of each row's moonlight: the ambient by
    ``NIGHT_FLOOR * (f - 1)``, the sky's zenith and horizon by ``SKY_NIGHT_FLOOR * (f - 1)``.
    """
    from .moon import night_factor, track_unix, weather_moon_lux

    track = track_unix(column_unix_times(airport.timezone, local_date, n), airport.lat, airport.lon)
    extra = night_factor(weather_moon_lux(track["lux"], moon_transmission())) - 1.0  # (5, N)
    light["ambient"] += extra[..., None] * NIGHT_FLOOR
    light["zenith"] += extra[..., None] * SKY_NIGHT_FLOOR
    light["horizon"] += extra[..., None] * SKY_NIGHT_FLOOR
    return track


# --------------------------------------------------------------------------- provider


class AmbientProvider:
    """Non-blocking ambient tables for an airport and changing dates.

    ``table_for(local_date)`` returns at once: the table for that date if it is ready,
    otherwise it starts deriving it on a worker thread (about 2 ms, see
    docs/lighting.md) and returns the nearest ready table meanwhile (a day apart the
    curves differ by a minute or two). Only the very first call, with nothing ready,
    derives synchronously; pass ``initial_date`` to do that in the constructor.
    """

    def __init__(
        self,
        airport: Airport,
        initial_date: date | None = None,
        minutes_per_texel: float = 1.0,
        lut: SkyLUT | None = None,
    ):
        self.airport = airport
        self.minutes_per_texel = minutes_per_texel
        self._lut = lut or default_lut()
        self._ready: dict[date, AmbientTable] = {}
        self._pending: dict[date, Future] = {}
        # A plain lock: nothing runs under it that could take it again (no done-callbacks,
        # see _harvest; tests/test_ambient.py forces the worker to finish first).
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ambient-bake")
        if initial_date is not None:
            self._ready[initial_date] = self._bake(initial_date)

    def _bake(self, d: date) -> AmbientTable:
        return bake(self.airport, d, self.minutes_per_texel, self._lut)

    def _harvest(self) -> None:
        """Move finished bakes from pending to ready. Call with the lock held.

        There is deliberately no ``Future.add_done_callback``: a callback runs in the
        calling thread when the future is already done, and it would then try to take
        the lock that ``table_for`` holds (a self-deadlock at the date change, issue 17).
        Finished work is picked up here, by the thread that asks for a table.
        """
        for d, fut in list(self._pending.items()):
            if not fut.done():
                continue
            del self._pending[d]
            exc = fut.exception()
            if exc is None:
                self._ready[d] = fut.result()
                for old in sorted(self._ready, key=lambda x: abs((x - d).days))[8:]:
                    del self._ready[old]
            else:
                log.error("ambient bake for %s failed: %s", d, exc)

    def is_ready(self, local_date: date) -> bool:
        with self._lock:
            self._harvest()
            return local_date in self._ready

    def table_for(self, local_date: date) -> AmbientTable:
        with self._lock:
            self._harvest()
            if local_date in self._ready:
                return self._ready[local_date]
            have = sorted(self._ready, key=lambda x: abs((x - local_date).days))
            if have:
                if local_date not in self._pending:
                    self._pending[local_date] = self._pool.submit(self._bake, local_date)
                return self._ready[have[0]]
        table = self._bake(local_date)  # nothing at all yet: the first call only
        with self._lock:
            self._ready[local_date] = table
        return table

    def wait(self, local_date: date, timeout: float | None = None) -> AmbientTable:
        """Block until the table for ``local_date`` is ready (tests, tools; not a frame)."""
        self.table_for(local_date)
        with self._lock:
            fut = self._pending.get(local_date)
        if fut is not None:
            fut.result(timeout)
        with self._lock:
            self._harvest()
            return self._ready[local_date]

    def close(self) -> None:
        self._pool.shutdown(wait=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------- the plot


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
        from .sun import keyframes_for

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


# --------------------------------------------------------------------------- doc figures


def _sky_texture_fig1(table: AmbientTable, lut: SkyLUT, elev: np.ndarray, path: Path) -> Path:
    """Paper Fig. 1 analogue: clear-sky colour over 24 h, horizon (bottom) to zenith (top).

    Recomputes the model's radiance for view elevations 0..90 deg (azimuth mean) at the
    table's sun elevations, then interpolates to every column.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .sky import SkyModel, SkyParams

    model = SkyModel(SkyParams(**{k: tuple(v) if isinstance(v, list) else v
                                  for k, v in lut.params.items()}))  # fmt: skip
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

    from .sun import SUNRISE_ELEVATION_DEG, T4_T6_ELEVATION_DEG, keyframes_for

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
    from .sun import DEFAULT_DATE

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
