"""The light points of the procedural airport: runway, approach and taxiway lights, the
apron floodlights, the tower's obstruction lights and the beacon, as
:class:`simplugin.scene.lights.LightGroup` lists (drawn by ``simplugin.render.lights``).

Apart from :mod:`.lamps` (the lamp pools baked into the night textures) because it needs
the apron masts of :mod:`.ground`, which itself bakes with :mod:`.lamps`.
"""

from __future__ import annotations

import numpy as np

from ..lights import LightGroup
from . import layout as L
from .ground import apron_lamps

# Aeronautical ground lights of the procedural airport (ICAO Annex 14 spacings, simplified:
# all lights omnidirectional). Intensities are the night brightness step in candela.
AL_WHITE = (1.0, 0.93, 0.78)  # incandescent/halogen white
AL_YELLOW = (1.0, 0.75, 0.2)
AL_GREEN = (0.15, 1.0, 0.4)
AL_RED = (1.0, 0.08, 0.04)
AL_BLUE = (0.2, 0.35, 1.0)
LED_WHITE = (1.0, 0.95, 0.88)


def airfield_lights():
    """The light points of the procedural airport (:class:`simplugin.scene.lights.LightGroup`
    list), from the layout in :mod:`.layout`: runway 09/27 edge (60 m, yellow over the last
    600 m), threshold (green) and end (red) bars, centreline (15 m; red/white over the last
    900 m, red over the last 300 m), touchdown-zone barrettes (30 m over 900 m), a simple
    approach light line with a crossbar at 300 m at both ends, taxiway edge (blue, 30 m) and
    centreline (green, 15 m), the apron's floodlights on their masts, the tower's
    obstruction lights and the rotating beacon (white and green, 12 rpm) on the first hangar."""
    groups: dict[tuple, list] = {}

    def add(kind, colour, cd, size, pts):
        groups.setdefault((kind, colour, cd, size), []).extend(pts)

    _runway_lights(add, L)
    _approach_lights(add, L)
    _taxiway_lights(add, L)
    # apron floodlights: the heads of the high masts (their light on the ground is baked)
    add("apron_flood", LED_WHITE, 8000.0, 5.0,
        [(lp.x, lp.height - 0.8, lp.z) for lp in apron_lamps()])  # fmt: skip
    # tower: obstruction lights at the mast top and around the cab roof
    tx, tz = L.TOWER_XZ
    f = L.TOWER_CAB_FLOOR
    roof = [(tx + 9.3 * np.cos(a), f + 7.1, tz + 9.3 * np.sin(a)) for a in np.arange(4) * np.pi / 2]
    add("obstruction", AL_RED, 100.0, 3.0, [(tx, f + 16.2, tz)] + roof)
    out = [
        LightGroup(kind, np.array(pts, np.float64), col, cd, size)
        for (kind, col, cd, size), pts in groups.items()
    ]
    # aerodrome beacon: rotating, white and green beams 180 deg apart, 12 rpm
    hx = (L.HANGARS[0][0] + L.HANGARS[0][2]) / 2
    hz = (L.HANGARS[0][1] + L.HANGARS[0][3]) / 2
    for col, phase in ((LED_WHITE, 0.0), (AL_GREEN, 180.0)):
        out.append(
            LightGroup(
                "beacon",
                np.array([[hx, 30.5, hz]]),
                col,
                20000.0,
                6.0,
                {"rpm": 12.0, "phase_deg": phase, "beam_deg": 6.0},
            )  # fmt: skip
        )
    return out


def _runway_lights(add, L) -> None:
    x0, x1, zc, half = L.RWY_X0, L.RWY_X1, L.RWY_Z, L.RWY_HALF
    # runway edge: both sides, 60 m, yellow in the last 600 m of each direction (bidirectional
    # lights show yellow towards the pilot only; from the side both halves read yellow-white)
    n = int(round((x1 - x0) / 60.0))
    for k in range(n + 1):
        x = x0 + k * (x1 - x0) / n
        col = AL_YELLOW if (x1 - x < 600.0 or x - x0 < 600.0) else AL_WHITE
        add(
            "runway_edge",
            col,
            2000.0,
            3.0,
            [(x, 0.35, zc - half - 1.5), (x, 0.35, zc + half + 1.5)],
        )
    # threshold (green, just before the runway) and end bars (red, on the runway end)
    zs = np.arange(zc - half + 1.5, zc + half - 1.4, 3.0)
    for xe, out in ((x0, -1.0), (x1, 1.0)):
        add("runway_threshold", AL_GREEN, 2000.0, 3.5, [(xe + 1.5 * out, 0.3, z) for z in zs])
        add("runway_end", AL_RED, 750.0, 3.0, [(xe - 1.0 * out, 0.1, z) for z in zs[::2]])
    # centreline: 15 m; from the far end: red over the last 300 m, red/white to 900 m
    n = int(round((x1 - x0) / 15.0))
    for k in range(1, n):
        x = x0 + k * 15.0
        to_end = min(x1 - x, x - x0)
        red = to_end < 300.0 or (to_end < 900.0 and k % 2)
        add("runway_centreline", AL_RED if red else AL_WHITE, 1000.0, 2.5, [(x, 0.05, zc)])
    # touchdown zone: barrettes of 3 lights, 30 m apart over the first 900 m from each end
    for xe, sgn in ((x0, 1.0), (x1, -1.0)):
        for k in range(2, 31):
            x = xe + sgn * 30.0 * k
            for side in (-1.0, 1.0):
                zb = zc + side * 9.0
                add("runway_tdz", AL_WHITE, 1000.0, 2.5,
                    [(x, 0.05, zb + side * d) for d in (0.0, 1.5, 3.0)])  # fmt: skip


def _approach_lights(add, L) -> None:
    """A centre row of 5-light barrettes every 30 m to 540 m, a crossbar at 300 m."""
    zc = L.RWY_Z
    for xe, out in ((L.RWY_X0, -1.0), (L.RWY_X1, 1.0)):
        for k in range(1, 19):
            x = xe + out * 30.0 * k
            h = 0.5 + 0.02 * 30.0 * k  # on masts following a gentle slope
            add("approach", AL_WHITE, 4000.0, 3.5, [(x, h, zc + d) for d in (-2, -1, 0, 1, 2)])
        x = xe + out * 300.0
        add("approach", AL_WHITE, 4000.0, 3.5,
            [(x, 6.5, zc + d) for d in np.arange(-15.0, 15.1, 2.5) if abs(d) > 3.0])  # fmt: skip


def _taxiway_lights(add, L) -> None:
    """Edge (blue, 30 m, 1.5 m outside the 23 m pavement) and centreline (green, 15 m)."""
    tw = 11.5 + 1.5
    segs_h = [(L.TWY_A_X0, L.TWY_A_X1, L.TWY_A_Z)]
    segs_v = [(x, L.RWY_Z + L.RWY_PAVED_HALF, L.TWY_A_Z) for x in L.RWY_CONNECTORS_X]
    segs_v += [(x, L.TWY_A_Z, L.APRON[1]) for x in L.APRON_CONNECTORS_X]
    segs_v += [(-1050.0, L.TWY_A_Z, -480.0), (1050.0, L.TWY_A_Z, -480.0)]
    junction_x = [x for x, _, _ in segs_v]
    for a, b, z in segs_h:
        for x in np.arange(a, b + 0.1, 15.0):
            add("taxiway_centreline", AL_GREEN, 100.0, 2.0, [(x, 0.05, z)])
        for x in np.arange(a, b + 0.1, 30.0):
            if any(abs(x - jx) < L.TWY_HALF + 2.0 for jx in junction_x):
                continue  # the junction's mouth
            for side in (-1.0, 1.0):
                add("taxiway_edge", AL_BLUE, 50.0, 2.5, [(x, 0.3, z + side * tw)])
    for x, za, zb in segs_v:
        lo, hi = sorted((za, zb))
        for z in np.arange(lo + 15.0, hi - 1.0, 15.0):
            add("taxiway_centreline", AL_GREEN, 100.0, 2.0, [(x, 0.05, z)])
        for z in np.arange(lo + 20.0, hi - 5.0, 30.0):
            add("taxiway_edge", AL_BLUE, 50.0, 2.5, [(x - tw, 0.3, z), (x + tw, 0.3, z)])
