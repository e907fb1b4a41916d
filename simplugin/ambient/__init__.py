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

The package: ``rows`` (the weather rows' light against sun elevation), ``table``
(:class:`AmbientTable`, its files and plot, :func:`bake`, the moonlit night), ``provider``
(:class:`AmbientProvider`), ``figures`` (the pictures of docs/lighting.md).
"""

from __future__ import annotations

from ..moon import NIGHT_FLOOR
from .figures import doc_figures
from .provider import AmbientProvider
from .rows import (
    CIE_OVERCAST_HORIZON,
    CIE_OVERCAST_MEAN,
    CLOUD_COLOUR_KEEP,
    GROUND_ALBEDO,
    SKY_NIGHT_FLOOR,
    WEATHER_PARAMS,
    WHITE_ELEVATION_DEG,
    chroma,
    clear_white_balance,
    weather_light,
)
from .table import (
    DEFAULT_ASSET,
    AmbientTable,
    add_moonlight,
    bake,
    column_times,
    column_unix_times,
    day_elevations,
    moon_transmission,
    plot_table,
)

__all__ = [
    "AmbientProvider",
    "AmbientTable",
    "CIE_OVERCAST_HORIZON",
    "CIE_OVERCAST_MEAN",
    "CLOUD_COLOUR_KEEP",
    "DEFAULT_ASSET",
    "GROUND_ALBEDO",
    "NIGHT_FLOOR",
    "SKY_NIGHT_FLOOR",
    "WEATHER_PARAMS",
    "WHITE_ELEVATION_DEG",
    "add_moonlight",
    "bake",
    "chroma",
    "clear_white_balance",
    "column_times",
    "column_unix_times",
    "day_elevations",
    "doc_figures",
    "moon_transmission",
    "plot_table",
    "weather_light",
]
