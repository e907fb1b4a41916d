"""Regenerate the README's pictures from the committed scene and ambient bake.

    python docs/make_figures.py [--scene PATH] [--size 640x360]

Writes docs/img/times_*.png and docs/img/times_strip.png (the paper's five times
from the tower cab), docs/img/weather_*.png and docs/img/weather_strip.png
(12:00 in the five weathers), docs/img/sky_*.png and docs/img/sky_strip.png (the sky
through a clear day, 06:00-21:00, from the runway threshold looking east along the
runway, and from the tower cab), docs/img/lights_*.png (the tower cab at night: light
points out to the far end of the runway, and the same at 1 km visibility) and
docs/img/moonrise.png (the full moon rising over runway 09/27, 2024-04-22).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from PIL import Image

HERE = Path(__file__).resolve().parent
IMG = HERE / "img"
TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")
SKY_TIMES = ("06:00", "09:00", "12:00", "18:00", "21:00")
WEATHERS = ("clear", "overcast", "rain", "snow", "fog")


def render(out: Path, *args: str) -> Image.Image:
    cmd = [sys.executable, "-m", "simplugin", "render", *args, "-o", str(out)]
    subprocess.run(cmd, check=True)
    return Image.open(out).convert("RGB")


def strip(images: list[Image.Image], labels: list[str], out: Path) -> None:
    from PIL import ImageDraw

    w, h = images[0].size
    sheet = Image.new("RGB", (w * len(images), h + 28), (20, 20, 20))
    draw = ImageDraw.Draw(sheet)
    for i, (im, label) in enumerate(zip(images, labels, strict=True)):
        sheet.paste(im, (i * w, 28))
        draw.text((i * w + 8, 7), label, fill=(235, 235, 235))
    sheet.save(out)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=None)
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--size", default="640x360")
    a = ap.parse_args()
    IMG.mkdir(exist_ok=True)
    common = ["--size", a.size, "--camera", a.camera] + (["--scene", a.scene] if a.scene else [])
    ims = [render(IMG / f"times_{t.replace(':', '')}.png", "--time", t, *common) for t in TIMES]
    strip(ims, [f"{t} local" for t in TIMES], IMG / "times_strip.png")
    ims = [
        render(IMG / f"weather_{w}.png", "--time", "12:00", "--weather", w, *common)
        for w in WEATHERS
    ]
    strip(ims, [f"12:00 {w}" for w in WEATHERS], IMG / "weather_strip.png")
    size = ["--size", a.size] + (["--scene", a.scene] if a.scene else [])
    for cam, tag in (("runway_threshold", "east"), (a.camera, "tower")):
        ims = [
            render(IMG / f"sky_{tag}_{t.replace(':', '')}.png", "--time", t, "--camera", cam, *size)
            for t in SKY_TIMES
        ]
        strip(ims, [f"{t} clear ({cam})" for t in SKY_TIMES], IMG / f"sky_strip_{tag}.png")
    big = ["--size", "1280x720", "--camera", a.camera] + (["--scene", a.scene] if a.scene else [])
    ims = [
        render(IMG / "lights_night_clear.png", "--time", "23:00", "--date", "2024-05-08", *big),
        render(IMG / "lights_night_1km.png", "--time", "23:00", "--date", "2024-05-08",
               "--visibility", "1000", *big),
    ]  # fmt: skip
    strip(ims, ["23:00 clear, new moon", "23:00, 1 km visibility"], IMG / "lights_strip.png")
    render(IMG / "moonrise.png", "--time", "20:15", "--date", "2024-04-22", "--size", "1280x720",
           "--camera", "runway_threshold", *(["--scene", a.scene] if a.scene else []))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
