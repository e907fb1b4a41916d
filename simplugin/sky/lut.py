"""The sky table against sun elevation (:class:`SkyLUT`) and its JSON form."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .atmosphere import SUN_SEMIDIAMETER_DEG, SkyParams

DEFAULT_LUT_ASSET = "ambient/sky_lut.json"


def _params_json(p: SkyParams) -> dict[str, Any]:
    out: dict[str, Any] = json.loads(json.dumps(asdict(p)))
    return out


@dataclass
class SkyLUT:
    """Sky quantities against sun elevation (white-balanced units, see :mod:`simplugin.sky`)."""

    elevation_deg: np.ndarray  # (M,) increasing
    direct_normal_rgb: np.ndarray  # (M, 3) direct beam on a surface facing the sun
    sky_irradiance: np.ndarray  # (M, 3) diffuse light on horizontal ground
    zenith: np.ndarray  # (M, 3) pi * radiance of the zenith
    horizon: np.ndarray  # (M, 3) pi * radiance 3 deg above the horizon, azimuth mean
    sky_mean: np.ndarray  # (M, 3) pi * mean radiance over the sky hemisphere (solid angle)
    params: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0  # time the bake of this table took

    def _interp(self, arr: np.ndarray, elevation_deg: ArrayLike) -> np.ndarray:
        e = np.asarray(elevation_deg, dtype=np.float64)
        if e.ndim == 0:  # one elevation (every frame): the two rows around it, lerped
            return self._interp_one(arr, float(e))
        e = np.clip(e, self.elevation_deg[0], self.elevation_deg[-1])
        return np.stack([np.interp(e, self.elevation_deg, arr[:, c]) for c in range(3)], -1)

    def _interp_one(self, arr: np.ndarray, e: float) -> np.ndarray:
        """``_interp`` of a scalar: np.interp's value, with a third of its numpy calls."""
        xs = self.elevation_deg
        if not e > xs[0]:  # (NaN too, as np.interp after the clip: the first row)
            return np.array(arr[0], np.float64) if not math.isnan(e) else np.full(3, np.nan)
        if e >= xs[-1]:
            return np.array(arr[-1], np.float64)
        i = int(np.searchsorted(xs, e, side="right")) - 1
        f = (e - xs[i]) / (xs[i + 1] - xs[i])
        out: np.ndarray = arr[i] + (arr[i + 1] - arr[i]) * f
        return out

    def direct_normal(self, elevation_deg: ArrayLike) -> np.ndarray:
        """Direct beam RGB through the clear air at this elevation (no disc cut-off)."""
        return self._interp(self.direct_normal_rgb, elevation_deg)

    def direct_horizontal(self, elevation_deg: ArrayLike) -> np.ndarray:
        """Direct light on horizontal ground: the beam times sin(e) times the visible disc."""
        e = np.asarray(elevation_deg, dtype=np.float64)
        x = np.clip((e + SUN_SEMIDIAMETER_DEG) / (2.0 * SUN_SEMIDIAMETER_DEG), 0.0, 1.0)
        frac = x * x * (3.0 - 2.0 * x) * np.maximum(np.sin(np.radians(e)), 0.0)
        return np.asarray(self.direct_normal(e) * np.asarray(frac)[..., None])

    def sky(self, elevation_deg: ArrayLike) -> np.ndarray:
        return self._interp(self.sky_irradiance, elevation_deg)

    def zenith_at(self, elevation_deg: ArrayLike) -> np.ndarray:
        return self._interp(self.zenith, elevation_deg)

    def horizon_at(self, elevation_deg: ArrayLike) -> np.ndarray:
        return self._interp(self.horizon, elevation_deg)

    def sky_mean_at(self, elevation_deg: ArrayLike) -> np.ndarray:
        return self._interp(self.sky_mean, elevation_deg)

    def to_json(self) -> dict[str, Any]:
        return {
            "model": "simplugin.sky: Rayleigh+Mie+ozone, single scattering ray-marched, "
            "Hillaire 2020 multiple scattering",
            "params": self.params,
            "bake_seconds": round(self.seconds, 3),
            "elevation_deg": self.elevation_deg.round(4).tolist(),
            "direct_normal_rgb": self.direct_normal_rgb.tolist(),
            "sky_irradiance": self.sky_irradiance.tolist(),
            "zenith": self.zenith.tolist(),
            "horizon": self.horizon.tolist(),
            "sky_mean": self.sky_mean.tolist(),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> SkyLUT:
        return cls(
            elevation_deg=np.asarray(d["elevation_deg"], dtype=np.float64),
            direct_normal_rgb=np.asarray(d["direct_normal_rgb"], dtype=np.float64),
            sky_irradiance=np.asarray(d["sky_irradiance"], dtype=np.float64),
            zenith=np.asarray(d["zenith"], dtype=np.float64),
            horizon=np.asarray(d["horizon"], dtype=np.float64),
            sky_mean=np.asarray(d["sky_mean"], dtype=np.float64),
            params=dict(d.get("params", {})),
            seconds=float(d.get("bake_seconds", 0.0)),
        )

    def save(self, path: Path) -> None:
        from ..outputs import write_text

        write_text(path, json.dumps(self.to_json(), separators=(",", ":")))

    @classmethod
    def load(cls, path: Path) -> SkyLUT:
        return cls.from_json(json.loads(Path(path).read_text()))


def default_elevations() -> np.ndarray:
    """Elevation grid: fine near the horizon where everything changes fast."""
    return np.unique(
        np.concatenate(
            [
                np.arange(-24.0, -6.0, 1.0),
                np.arange(-6.0, 12.0, 0.25),
                np.arange(12.0, 30.0, 1.0),
                np.arange(30.0, 90.001, 3.0),
            ]
        )
    )
