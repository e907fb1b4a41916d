"""Day and night textures of the ground: field, runway, pavement (taxiways, roads, car
parks, plazas) and the apron with its high-mast lamp pools baked from the lamp positions."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from . import layout as L
from .lamps import Lamp, bake_lamp_pools
from .paint import SIZE, add_glows, compose_night, draw_text, fractal_noise, to_rgba

NIGHT_AMBIENT = 0.015  # linear multiplier of the albedo: starlight / sky glow
SODIUM = (1.0, 0.72, 0.42)
LED = (1.0, 0.94, 0.84)
WHITE_LIGHT = (1.0, 0.93, 0.75)
GREEN_LIGHT = (0.2, 1.0, 0.45)
BLUE_LIGHT = (0.25, 0.4, 1.0)
RED_LIGHT = (1.0, 0.12, 0.08)

MAST_HEIGHT = 20.0
MAST_INTENSITY = 360.0  # E = 0.9 (albedo almost fully lit) directly under a 20 m mast


def apron_lamps() -> list[Lamp]:
    """High-mast lamps on the apron (positions also used for the mast geometry)."""
    lamps = []
    for k in range(13):  # between the terminal stands, behind the tails
        lamps.append(Lamp(-480.0 + 80.0 * k, -242.0, MAST_HEIGHT, MAST_INTENSITY, LED))
    for k in range(16):  # along the north edge of the apron
        lamps.append(Lamp(-750.0 + 100.0 * k, -440.0, MAST_HEIGHT, MAST_INTENSITY, LED))
    for x in (-700.0, -620.0, 620.0, 700.0):  # remote stands
        lamps.append(Lamp(x, -345.0, MAST_HEIGHT, MAST_INTENSITY, LED))
    return lamps


def terminal_spill() -> list[Lamp]:
    """Weak, low 'lamps' along the glazed airside façade: the light of the lit windows."""
    x0, z0, x1, _ = L.TERMINAL
    return [Lamp(x, z0 - 1.0, 8.0, 14.0, (1.0, 0.85, 0.6)) for x in np.arange(x0 + 12.5, x1, 25.0)]


def _asphalt(rng, h, w, base=(62, 64, 66), amp=14.0, cells=16):
    n = fractal_noise(rng, (h, w), cells, 4) - 0.5
    fine = rng.normal(0, 4.0, (h, w))
    img = np.asarray(base, float)[None, None, :] + (amp * n + fine)[..., None]
    return img


def _clip(a):
    return np.clip(a, 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------- grass


def paint_grass(rng: np.random.Generator, lamps: list[Lamp]):
    s = SIZE
    m_per_px = 2 * L.HALF_EXTENT / s
    n1 = fractal_noise(rng, (s, s), 8, 5)
    img = np.empty((s, s, 3))
    img[:] = (84, 106, 58)
    img += ((n1 - 0.5) * 40)[..., None] * np.array([0.6, 1.0, 0.4])
    img += rng.normal(0, 3, (s, s, 1))
    pil = Image.fromarray(_clip(img))
    d = ImageDraw.Draw(pil)

    def px(x, z):
        return (x + L.HALF_EXTENT) / m_per_px, (z + L.HALF_EXTENT) / m_per_px

    # farmland outside the airfield fence
    fence = (-1750.0, -1050.0, 1750.0, 400.0)
    palette = [
        (118, 128, 62),
        (150, 140, 80),
        (96, 120, 54),
        (130, 104, 70),
        (170, 160, 100),
        (104, 130, 70),
    ]
    y = -L.HALF_EXTENT
    while y < L.HALF_EXTENT:
        hgt = float(rng.uniform(150, 380))
        x = -L.HALF_EXTENT
        while x < L.HALF_EXTENT:
            wid = float(rng.uniform(150, 420))
            cx, cz = x + wid / 2, y + hgt / 2
            inside = fence[0] < cx < fence[2] and fence[1] < cz < fence[3]
            if not inside:
                c = palette[int(rng.integers(len(palette)))]
                d.rectangle([*px(x + 4, y + 4), *px(x + wid - 4, y + hgt - 4)], fill=c)
            x += wid
        y += hgt
    # mowing strips inside the fence, the fence road
    d.rectangle(
        [*px(fence[0], fence[1]), *px(fence[2], fence[3])], outline=(150, 146, 136), width=2
    )
    day = np.asarray(pil, float)
    mown = np.zeros((s, s), bool)
    (a, b), (c, e) = px(fence[0], fence[1]), px(fence[2], fence[3])
    mown[int(b) + 2 : int(e) - 1, int(a) + 2 : int(c) - 1] = True
    stripes = (np.arange(s) // 6) % 2
    day[mown] += (stripes[:, None].repeat(s, 1)[mown] * 6.0)[:, None]
    day = to_rgba(_clip(day))
    light = bake_lamp_pools(
        (-L.HALF_EXTENT, -L.HALF_EXTENT, L.HALF_EXTENT, L.HALF_EXTENT), (s, s), lamps
    )
    night = compose_night(day, NIGHT_AMBIENT + light)
    return day, night


# --------------------------------------------------------------------------- runway

_RPX = 256 / (2 * L.RWY_PAVED_HALF)  # px per metre across and along (same scale)


def _rwy_column(rng, kind: str):
    """One runway column (256 x 1024): across a in [0, 60] m, along l in [0, 240] m from the
    runway end (row 0). ``kind``: "09", "27", "tdz", "plain"."""
    w, h = 256, SIZE
    k = _RPX
    img = _asphalt(rng, h, w, (58, 60, 63), 16.0, 12)
    a = (np.arange(w) + 0.5) / k
    shoulder = (a < 30 - L.RWY_HALF) | (a > 30 + L.RWY_HALF)
    img[:, shoulder] += np.array([22.0, 20.0, 14.0])
    if kind in ("09", "27", "tdz"):  # rubber deposits along the touchdown zone
        rub = np.exp(-((a - 30 - 5) ** 2) / 18) + np.exp(-((a - 30 + 5) ** 2) / 18)
        streak = fractal_noise(rng, (h, w), 6, 3)
        img -= (22 * rub[None, :] * streak)[..., None]
    pil = Image.fromarray(_clip(img))
    d = ImageDraw.Draw(pil)
    white = (226, 226, 220)

    def rect(a0, l0, a1, l1, fill=white):
        d.rectangle([a0 * k, l0 * k, a1 * k - 1, l1 * k - 1], fill=fill)

    e0, e1 = 30 - L.RWY_HALF, 30 + L.RWY_HALF
    rect(e0, 0, e0 + 0.9, 240)
    rect(e1 - 0.9, 0, e1, 240)
    if kind in ("09", "27"):
        for side in (-1, 1):  # piano keys
            for i in range(6):
                inner = 1.8 + i * 3.4
                lo, hi = sorted((30 + side * inner, 30 + side * (inner + 1.8)))
                rect(lo, 6, hi, 36)
        # designator, 9 m tall, drawn upright and turned 180 degrees (read on approach)
        tw, th = 11.0, 9.0
        glyph = Image.new("L", (int(tw * k), int(th * k)), 0)
        gd = ImageDraw.Draw(glyph)
        cw = glyph.width / 11.0
        draw_text(gd, 0, 0, kind, cw, 255, cell_h=glyph.height / 7.0)
        glyph = glyph.rotate(180)
        pil.paste(Image.new("RGB", glyph.size, white), (int((30 - tw / 2) * k), int(48 * k)), glyph)
        for side in (-1, 1):  # touchdown zone: three bars each side at 150 m
            for i in range(3):
                lo, hi = sorted((30 + side * (3 + i * 3.0), 30 + side * (4.8 + i * 3.0)))
                rect(lo, 150, hi, 172.5)
        cl_start = 72.0
    elif kind == "tdz":
        for side in (-1, 1):
            lo, hi = sorted((30 + side * 9, 30 + side * 15))
            rect(lo, 60, hi, 120)  # aiming point (300 m)
            for i in range(2):
                lo, hi = sorted((30 + side * (3 + i * 3.0), 30 + side * (4.8 + i * 3.0)))
                rect(lo, 210, hi, 232.5)  # touchdown zone pairs (450 m)
        cl_start = 0.0
    else:
        cl_start = 0.0
    for l0 in np.arange(cl_start, 240, 48.0):
        rect(29.55, l0, 30.45, min(l0 + 30, 240))
    day = np.asarray(pil, float)
    day += rng.normal(0, 2.0, day.shape)
    day = to_rgba(_clip(day))
    # night: edge lights every 60 m, centre-line lights every 15 m, threshold lights
    em = np.zeros((h, w, 3))
    edge_pts = [
        (aa * k, ll * k) for ll in np.arange(0, 240, 60.0) + 1.0 for aa in (e0 - 0.6, e1 + 0.6)
    ]
    add_glows(em, edge_pts, WHITE_LIGHT, 1.6, 5.0, 2.5)
    cl_pts = [(30.6 * k, ll * k) for ll in np.arange(7.5, 240, 15.0)]
    add_glows(em, cl_pts, WHITE_LIGHT, 1.2, 3.5, 1.6)
    if kind in ("09", "27"):
        th_pts = [(aa * k, 1.0 * k) for aa in np.arange(e0, e1 + 0.1, 3.0)]
        add_glows(em, th_pts, GREEN_LIGHT, 1.6, 5.0, 2.5)
    night = compose_night(day, NIGHT_AMBIENT + 0.25 * em.mean(axis=2, keepdims=True), em)
    return day, night


def paint_runway(rng: np.random.Generator):
    cols = [_rwy_column(rng, kind) for kind in ("09", "27", "tdz", "plain")]
    day = np.concatenate([c[0] for c in cols], axis=1)
    night = np.concatenate([c[1] for c in cols], axis=1)
    return day, night


# --------------------------------------------------------------------------- pavement


def _periodic_lamps(tile_w, tile_h, positions, height, intensity, colour):
    out = []
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            for x, z in positions:
                out.append(Lamp(x + i * tile_w, z + j * tile_h, height, intensity, colour))
    return out


_WHITE = (220, 220, 214)  # road and car park markings


def paint_pavement(rng: np.random.Generator):
    day = np.zeros((SIZE, SIZE, 4), np.uint8)
    night = np.zeros((SIZE, SIZE, 4), np.uint8)
    # one generator, drawn in this order: the taxiways, the road, the car park, the plaza
    _taxiway_columns(rng, day, night)
    _road_columns(rng, day, night)
    _carpark_tile(rng, day, night)
    _plaza_tile(rng, day, night)
    return day, night


def _taxiway_columns(rng: np.random.Generator, day: np.ndarray, night: np.ndarray) -> None:
    """Taxiway columns (30 m x 240 m), with and without the centre line."""
    k = 128 / (2 * L.TWY_HALF)
    yellow = (222, 180, 40)
    for reg, lines in ((L.PAV_TWY, True), (L.PAV_TWY_PLAIN, False)):
        img = _asphalt(rng, SIZE, 128, (66, 67, 68), 12.0, 10)
        a = (np.arange(128) + 0.5) / k
        img[:, (a < 3.5) | (a > 26.5)] += np.array([20.0, 18.0, 12.0])
        pil = Image.fromarray(_clip(img))
        d = ImageDraw.Draw(pil)
        for e in (3.5, 26.2):
            d.rectangle([e * k, 0, (e + 0.3) * k, SIZE], fill=yellow)
        if lines:
            d.rectangle([14.8 * k, 0, 15.2 * k, SIZE], fill=yellow)
        dd = to_rgba(pil)
        em = np.zeros((SIZE, 128, 3))
        add_glows(
            em,
            [(aa * k, ll * k) for ll in np.arange(30, 240, 60.0) for aa in (2.6, 27.4)],
            BLUE_LIGHT,
            1.4,
            4.0,
            2.5,
        )
        if lines:
            add_glows(
                em,
                [(15.0 * k, ll * k) for ll in np.arange(15, 240, 30.0)],
                GREEN_LIGHT,
                1.2,
                3.5,
                1.8,
            )
        nn = compose_night(dd, NIGHT_AMBIENT + 0.2 * em.mean(axis=2, keepdims=True), em)
        day[:, reg[0] : reg[2]] = dd
        night[:, reg[0] : reg[2]] = nn


def _road_columns(rng: np.random.Generator, day: np.ndarray, night: np.ndarray) -> None:
    """Road columns (18 m across in 128 px, 240 m along in 1024 px), lit and unlit."""
    ka, kl = 128 / (2 * L.ROAD_HALF), SIZE / L.ROAD_TILE
    img = _asphalt(rng, SIZE, 128, (70, 70, 72), 10.0, 10)
    pil = Image.fromarray(_clip(img))
    d = ImageDraw.Draw(pil)
    for e in (1.0, 16.85):
        d.rectangle([e * ka, 0, (e + 0.15) * ka, SIZE], fill=_WHITE)
    for ll in np.arange(0, 240, 10.0):
        d.rectangle([8.9 * ka, ll * kl, 9.1 * ka, (ll + 4) * kl], fill=_WHITE)
    dd = to_rgba(pil)
    road_lamps = [
        Lamp(a, along + L.ROAD_TILE * i, 10.0, 60.0, SODIUM)
        for i in (-1, 0, 1)
        for a, along in L.ROAD_LAMPS
    ]
    light = bake_lamp_pools((0.0, 0.0, 2 * L.ROAD_HALF, L.ROAD_TILE), (128, SIZE), road_lamps)
    reg = L.PAV_ROAD
    day[:, reg[0] : reg[2]] = dd
    night[:, reg[0] : reg[2]] = compose_night(dd, NIGHT_AMBIENT + light)
    reg = L.PAV_ROAD_UNLIT  # the same road, without street lamps
    day[:, reg[0] : reg[2]] = dd
    night[:, reg[0] : reg[2]] = compose_night(dd, NIGHT_AMBIENT)


def _carpark_tile(rng: np.random.Generator, day: np.ndarray, night: np.ndarray) -> None:
    """Car park tile (60 m x 60 m in 512 px)."""
    kc = 512 / L.CARPARK_TILE
    img = _asphalt(rng, 512, 512, (74, 74, 76), 10.0, 8)
    pil = Image.fromarray(_clip(img))
    d = ImageDraw.Draw(pil)
    for z0, z1 in ((0, 5), (12, 17), (17, 22), (29, 34), (34, 39), (46, 51), (51, 56)):
        for x in np.arange(0, 60.01, 2.5):
            d.rectangle([x * kc, z0 * kc, x * kc + 1, z1 * kc], fill=_WHITE)
        d.rectangle([0, z0 * kc, 512, z0 * kc + 1], fill=_WHITE)
    d.rectangle([0, 56 * kc, 512, 60 * kc], fill=(130, 128, 122))  # footpath
    dd = to_rgba(pil)
    lamps = _periodic_lamps(60.0, 60.0, [L.CARPARK_LAMP], 12.0, 110.0, SODIUM)
    light = bake_lamp_pools((0.0, 0.0, 60.0, 60.0), (512, 512), lamps)
    x0, y0, x1, y1 = L.PAV_CARPARK
    day[y0:y1, x0:x1] = dd
    night[y0:y1, x0:x1] = compose_night(dd, NIGHT_AMBIENT + light)


def _plaza_tile(rng: np.random.Generator, day: np.ndarray, night: np.ndarray) -> None:
    """Plaza tile: concrete pavers."""
    img = np.empty((512, 512, 3))
    img[:] = (138, 136, 130)
    img += ((fractal_noise(rng, (512, 512), 8, 3) - 0.5) * 18)[..., None]
    img += rng.normal(0, 3, (512, 512, 1))
    yy, xx = np.mgrid[0:512, 0:512]
    joints = ((xx % 43) < 1) | ((yy % 43) < 1)
    img[joints] -= 22
    dd = to_rgba(_clip(img))
    lamps = _periodic_lamps(60.0, 60.0, [L.PLAZA_LAMP], 12.0, 100.0, LED)
    light = bake_lamp_pools((0.0, 0.0, 60.0, 60.0), (512, 512), lamps)
    x0, y0, x1, y1 = L.PAV_PLAZA
    day[y0:y1, x0:x1] = dd
    night[y0:y1, x0:x1] = compose_night(dd, NIGHT_AMBIENT + light)


# --------------------------------------------------------------------------- apron

_AX = 2048 / (L.APRON[2] - L.APRON[0])  # px per metre east
_AZ = 512 / (L.APRON[3] - L.APRON[1])  # px per metre south


def _apx(x, z):
    return (x - L.APRON[0]) * _AX, (z - L.APRON[1]) * _AZ


def stands() -> list[tuple[str, float, float, float, str]]:
    """(stand id, x, nose z, heading, size) of every stand on the apron."""
    out = []
    for i, x in enumerate(L.GATE_X):
        out.append((f"A{i + 1}", x, L.STAND_NOSE_Z, 180.0, "wide" if i in (5, 6) else "narrow"))
    for i, x in enumerate((-740.0, -660.0, -580.0, 580.0, 660.0, 740.0)):
        out.append((f"R{i + 1}", x, -292.0, 180.0, "narrow"))
    for i, x in enumerate((-240.0, -80.0, 80.0, 240.0)):
        out.append((f"B{i + 1}", x, -300.0, 180.0, "narrow"))
    return out


_APRON_PX = (2048, 512)  # the apron texture before packing: 2048 x 512 px


def paint_apron(rng: np.random.Generator, lamps: list[Lamp]):
    pil = Image.fromarray(_clip(_apron_concrete(rng)))
    _apron_markings(pil)
    day_full = to_rgba(pil)
    night_full = _apron_night(day_full, lamps)

    def pack(full):
        return np.concatenate([full[:, :1024], full[:, 1024:]], axis=0)

    return pack(day_full), pack(night_full)


def _apron_concrete(rng: np.random.Generator) -> np.ndarray:
    """The apron's concrete (h, w, 3) as floats: noise, slab joints, oil stains at the stands."""
    w, h = _APRON_PX
    img = np.empty((h, w, 3))
    img[:] = (150, 149, 143)
    img += ((fractal_noise(rng, (h, w), 12, 5) - 0.5) * 26)[..., None]
    img += rng.normal(0, 3.0, (h, w, 1))
    # concrete slab joints every 7.5 m
    xs = (np.arange(w) + 0.5) / _AX
    zs = (np.arange(h) + 0.5) / _AZ
    img[:, (xs % 7.5) < 1.0 / _AX] -= 10
    img[(zs % 7.5) < 1.0 / _AZ, :] -= 10
    # oil stains at the stands
    for _sid, x, zn, _hd, size in stands():
        for _ in range(6):
            sx, sz = x + rng.normal(0, 4), zn - rng.uniform(5, 40 if size == "narrow" else 55)
            px, pz = _apx(sx, sz)
            r = rng.uniform(2, 5)
            yy, xx = np.ogrid[0:h, 0:w]
            m = ((xx - px) / (r * _AX)) ** 2 + ((yy - pz) / (r * _AZ)) ** 2 < 1
            img[m] -= 25
    return img


_APRON_YELLOW = (226, 184, 36)


def _apron_markings(pil: Image.Image) -> None:
    """Taxilane and service-road lines, and each stand's lead-in, stop bar, box and number."""
    d = ImageDraw.Draw(pil)
    yellow, red, white = _APRON_YELLOW, (190, 40, 36), (230, 230, 226)

    def line(x0, z0, x1, z1, fill, width_m=0.5):
        a, b = _apx(x0, z0)
        c, e = _apx(x1, z1)
        d.line([a, b, c, e], fill=fill, width=max(1, int(round(width_m * _AX))))

    for z in (L.TAXILANE_Z, -410.0):  # taxilane centre lines
        line(L.APRON[0], z, L.APRON[2], z, yellow)
    for cx in L.APRON_CONNECTORS_X:
        line(cx, L.APRON[1], cx, -410.0, yellow)
    # service road between the stands' tails and the taxilane
    line(L.APRON[0], L.APRON_LANE_Z - 5, L.APRON[2], L.APRON_LANE_Z - 5, white, 0.3)
    line(L.APRON[0], L.APRON_LANE_Z + 5, L.APRON[2], L.APRON_LANE_Z + 5, white, 0.3)
    for x in np.arange(L.APRON[0], L.APRON[2], 8.0):
        line(x, L.APRON_LANE_Z, x + 4, L.APRON_LANE_Z, white, 0.3)
    # road along the terminal (behind the noses)
    line(L.APRON[0], -152.0, L.APRON[2], -152.0, white, 0.3)
    for sid, x, zn, _hd, size in stands():
        tail = zn - (62 if size == "wide" else 42)
        entry = -410.0 if sid.startswith("R") else L.TAXILANE_Z
        line(x, zn - 2, x, entry, yellow)
        line(x - 3, zn - 1.5, x + 3, zn - 1.5, yellow, 0.6)  # stop bar
        half = 34 if size == "wide" else 19
        for sx in (x - half - 2, x + half + 2):
            line(sx, zn + 8, sx, tail, red, 0.3)
        line(x - half - 2, tail, x + half + 2, tail, red, 0.3)
        _stand_number(pil, sid, x + 5.0, zn - 30.0)


def _stand_number(pil: Image.Image, label: str, tx: float, tz: float) -> None:
    """A stand number, 6 m tall, read from the taxilane, its top left at (tx, tz)."""
    cell = 1.0
    pxx, pzz = _apx(tx, tz)
    glyph = Image.new("L", (int(6 * cell * len(label) * _AX), int(7 * cell * _AZ)), 0)
    draw_text(ImageDraw.Draw(glyph), 0, 0, label, cell * _AX, 255, cell_h=cell * _AZ)
    pil.paste(Image.new("RGB", glyph.size, _APRON_YELLOW), (int(pxx), int(pzz)), glyph)


def _apron_night(day_full: np.ndarray, lamps: list[Lamp]) -> np.ndarray:
    """Night: the high-mast pools, the facade spill, taxilane centre-line lights. The pools
    are smooth: baked at half resolution and interpolated."""
    w, h = _APRON_PX
    half = bake_lamp_pools(L.APRON, (w // 2, h // 2), list(lamps) + terminal_spill())
    light = np.stack(
        [
            np.asarray(
                Image.fromarray(half[..., c].astype(np.float32), "F").resize(
                    (w, h), Image.Resampling.BILINEAR
                )
            )
            for c in range(3)
        ],
        axis=2,
    ).astype(np.float64)
    em = np.zeros((h, w, 3))
    pts = [
        _apx(x, z)
        for z in (L.TAXILANE_Z, -410.0)
        for x in np.arange(L.APRON[0] + 15, L.APRON[2], 30.0)
    ]
    add_glows(em, pts, GREEN_LIGHT, 1.2, 2.5, 1.5)
    return compose_night(day_full, NIGHT_AMBIENT + light, em)
