"""Three ``simplugin run`` processes, one channel each, on one host link; the panorama.

A host thread writes the same NMEA stream (ZDA with centiseconds, $PSIMT rate, $PSIMW) to
three pty pairs at 10 Hz (a pty fan-out: one serial link per image generator, as a rig
with a serial splitter has). Each process renders its channel (heading -60, 0, +60 degrees,
64 degrees wide, so neighbours overlap by 4 degrees), logs every frame's counter, wall time
and simulated time (``--sync-log``) and saves the frame at one simulated instant
(``--capture-at``). Printed: how far apart the channels' simulated times are at the same
wall time, and at the captured frames, in frames; the seam check compares the overlap of
neighbouring channels on a cylinder. Writes the panorama PNG.

    .venv/bin/python bench/multichannel.py [--scene test] [--size 640x400] [--out docs/img/panorama.png]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
import tty
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bus_adapters.nmea import encode_rate, encode_weather, encode_zda  # noqa: E402

HEADINGS = (-60.0, 0.0, 60.0)
HFOV = 64.0  # 60 degrees each, plus 2 degrees of overlap on each side


class FanOutHost:
    """Writes the host's sentences to every pty master at ``hz``.

    Its clock stands still at ``start_utc`` (rate 0) until every image generator has sent
    a status back (``$PSIMS``: it is up and locked to the stream), then runs at ``rate``
    from ``released`` (wall time) on, as a host waits for its channels before it starts.
    """

    def __init__(self, n: int, start_utc: datetime, rate: float = 1.0, hz: float = 10.0):
        self.pairs = [os.openpty() for _ in range(n)]
        for master, slave in self.pairs:
            tty.setraw(slave)
            os.set_blocking(master, False)
        self.paths = [os.ttyname(slave) for _, slave in self.pairs]
        self.start_utc, self.run_rate, self.hz = start_utc, rate, hz
        self.rate = 0.0
        self.released: float | None = None
        self.status_seen = [False] * n
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def host_utc(self, wall: float) -> datetime:
        if self.released is None:
            return self.start_utc
        return self.start_utc + timedelta(seconds=self.run_rate * (wall - self.released))

    def _read_status(self) -> None:
        for i, (master, _) in enumerate(self.pairs):
            try:
                data = os.read(master, 4096)
            except (BlockingIOError, OSError):
                continue
            if b"$PSIMS" in data:
                self.status_seen[i] = True
        if self.released is None and all(self.status_seen):
            self.released, self.rate = time.time(), self.run_rate

    def _run(self) -> None:
        while not self._stop.is_set():
            self._read_status()
            utc = self.host_utc(time.time())
            sod = utc.hour * 3600 + utc.minute * 60 + utc.second + utc.microsecond / 1e6
            lines = [
                encode_zda(sod, utc.date()),
                encode_rate(self.rate),
                encode_weather("clear", 0.0, 30000.0, 0.2),
            ]
            data = "".join(line + "\r\n" for line in lines).encode()
            for master, _ in self.pairs:
                try:
                    os.write(master, data)
                except OSError:
                    pass
            self._stop.wait(1.0 / self.hz)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(2)
        for master, slave in self.pairs:
            os.close(master)
            os.close(slave)


def run_rig(
    out_dir: Path,
    scene: str | None = "test",
    size: tuple[int, int] = (480, 300),
    capture_after_s: float = 3.0,
    duration_s: float = 120.0,
    start_utc: datetime = datetime(2024, 5, 1, 10, 0, 0, tzinfo=timezone.utc),
    python: str = sys.executable,
) -> dict:
    """Run the three channels; returns figures and the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    capture_at = start_utc + timedelta(seconds=capture_after_s)  # after the host's release
    with FanOutHost(len(HEADINGS), start_utc) as host:
        procs = []
        for i, (heading, path) in enumerate(zip(HEADINGS, host.paths, strict=True)):
            cmd = [
                python, "-m", "simplugin", "run",
                "--source", f"serial://{path}?baud=115200",
                "--offscreen", "--size", f"{size[0]}x{size[1]}",
                "--fps", "30", "--duration", str(duration_s + 30),
                "--channel-heading", str(heading), "--hfov", str(HFOV),
                "--capture-at", f"{capture_at:%H:%M:%S}",
                "--capture", str(out_dir / f"channel{i}.png"),
                "--sync-log", str(out_dir / f"sync{i}.csv"),
                "--report", str(out_dir / f"report{i}.json"),
            ]  # fmt: skip
            if scene is not None:
                cmd += ["--scene", scene]
            procs.append(
                subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            )
        # every channel saves its frame at the same simulated instant; then they are stopped
        # (SIGINT: the loop's finally writes the report and the sync log)
        captures = [out_dir / f"channel{i}.png" for i in range(len(HEADINGS))]
        for c in captures:
            c.unlink(missing_ok=True)
        deadline = time.time() + duration_s
        while time.time() < deadline and not all(c.is_file() for c in captures):
            if any(p.poll() is not None for p in procs):
                break
            time.sleep(0.2)
        time.sleep(1.0)
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        outs = [p.communicate(timeout=60)[0].decode() for p in procs]
        released = host.released
    for i, (p, out) in enumerate(zip(procs, outs, strict=True)):
        if not (out_dir / f"report{i}.json").is_file() or not captures[i].is_file():
            raise RuntimeError(f"channel {i} failed ({p.returncode}):\n{out}")
    reports = [json.loads((out_dir / f"report{i}.json").read_text()) for i in range(3)]
    logs = [read_sync(out_dir / f"sync{i}.csv") for i in range(3)]
    return {
        "reports": reports,
        "logs": logs,
        "images": [out_dir / f"channel{i}.png" for i in range(3)],
        "sync": sync_figures(logs, reports, released),
        "released": released,
    }


def read_sync(path: Path) -> dict:
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    wall = np.array([float(r["wall_unix_s"]) for r in rows])
    sim = np.array([datetime.fromisoformat(r["sim_utc"]).timestamp() for r in rows])
    frame = np.array([int(r["frame"]) for r in rows])
    return {"wall": wall, "sim": sim, "frame": frame}


def sync_figures(logs, reports, released: float | None) -> dict:
    """How far apart the channels' simulated times are, in each one's frame periods."""
    if released is None:
        raise RuntimeError("the host never saw every channel's status")
    # over the common span from a second after the host's clock started
    t0 = max([lg["wall"][0] for lg in logs] + [released + 1.0])
    t1 = min(lg["wall"][-1] for lg in logs)
    grid = np.linspace(t0, t1, 200)
    sims = np.array([np.interp(grid, lg["wall"], lg["sim"]) for lg in logs])
    spread = sims.max(axis=0) - sims.min(axis=0)  # simulated s at the same wall time
    periods = [float(np.median(np.diff(lg["wall"]))) for lg in logs]
    caps = [r["capture_at"] for r in reports]
    cap_sims = [datetime.fromisoformat(c["sim_utc"]).timestamp() for c in caps]
    # each channel saves the first of its frames at or after the instant, so two saved
    # frames can be at most one of their own frame steps apart (the simulated time from the
    # frame before the saved one to it): the bound the saved frames are held to
    gaps = []
    for lg, c in zip(logs, caps, strict=True):
        at = int(np.searchsorted(lg["frame"], c["frame"]))
        gaps.append(float(lg["sim"][at] - lg["sim"][at - 1]) if 0 < at < len(lg["sim"]) else 0.0)
    # "one frame": the frame period of the slowest channel (its median), since no channel
    # can show an instant between two of its own frames
    frame = max(periods)
    return {
        "frame_period_s": periods,
        "max_spread_s": float(spread.max()),
        "median_spread_s": float(np.median(spread)),
        "max_spread_frames": float(spread.max() / frame),
        "capture_frames": [c["frame"] for c in caps],
        "capture_sim_utc": [c["sim_utc"] for c in caps],
        "capture_spread_s": float(max(cap_sims) - min(cap_sims)),
        "capture_spread_frames": float((max(cap_sims) - min(cap_sims)) / frame),
        "capture_steps_s": gaps,
        "fps": [r["fps_mean"] for r in reports],
    }


def reproject(images, views, projections, px_per_deg: float | None = None, headings=None):
    """The channels on one equirectangular panorama (azimuth x elevation, degrees), each
    pixel's ray mapped through every channel's own view and projection (from its report).
    Returns (panorama, per-channel layers with NaN outside the channel, azimuths). A column
    takes the channel whose heading is nearest; the rows are those every column has."""
    h, w = images[0].shape[:2]
    looks = [_look(np.asarray(v)) for v in views]
    if headings is not None:  # a deliberately wrong heading, for the seam check's control
        views = [
            _turn(np.asarray(v), hd - lk[0])
            for v, hd, lk in zip(views, headings, looks, strict=True)
        ]
        looks = [_look(np.asarray(v)) for v in views]
    heads = [lk[0] for lk in looks]
    hfov = 2.0 * math.degrees(math.atan(1.0 / np.asarray(projections[0])[0, 0]))
    vfov = 2.0 * math.degrees(math.atan(1.0 / np.asarray(projections[0])[1, 1]))
    px_per_deg = px_per_deg or w / hfov
    az0, az1 = min(heads) - hfov / 2.0, max(heads) + hfov / 2.0
    pitch = float(np.mean([lk[1] for lk in looks]))
    el0, el1 = pitch - vfov / 2.0, pitch + vfov / 2.0
    az = az0 + (np.arange(int(round((az1 - az0) * px_per_deg))) + 0.5) / px_per_deg
    el = el1 - (np.arange(int(round((el1 - el0) * px_per_deg))) + 0.5) / px_per_deg
    A, E = np.meshgrid(np.radians(az), np.radians(el))
    # world direction (+X east, +Y up, -Z north)
    d = np.stack([np.sin(A) * np.cos(E), np.sin(E), -np.cos(A) * np.cos(E), np.zeros_like(A)], -1)
    layers = []
    for img, view, proj in zip(images, views, projections, strict=True):
        clip = d @ (np.asarray(proj) @ np.asarray(view)).T
        wc = clip[..., 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            nx, ny = clip[..., 0] / wc, clip[..., 1] / wc
        inside = (wc > 0) & (np.abs(nx) <= 1) & (np.abs(ny) <= 1)
        xx = (nx + 1.0) / 2.0 * w - 0.5
        yy = (1.0 - ny) / 2.0 * h - 0.5
        layer = bilinear(img.astype(np.float64), np.nan_to_num(xx), np.nan_to_num(yy))
        layer[~inside] = np.nan
        layers.append(layer)
    nearest = np.argmin(np.abs(az[:, None] - np.array(heads)[None, :]), axis=1)
    pano = np.full((len(el), len(az), 3), np.nan)
    for i, layer in enumerate(layers):
        cols = nearest == i
        pano[:, cols] = layer[:, cols]
    rows = ~np.isnan(pano[..., 0]).any(axis=1)  # the rows every column has
    pano, layers = pano[rows], [layer[rows] for layer in layers]
    return pano.clip(0, 255).astype(np.uint8), layers, az


def _look(view: np.ndarray) -> tuple[float, float]:
    f = -view[2, :3]  # the camera's forward, world
    e, n, u = f[0], -f[2], f[1]
    return math.degrees(math.atan2(e, n)), math.degrees(math.atan2(u, math.hypot(e, n)))


def _turn(view: np.ndarray, deg: float) -> np.ndarray:
    """``view`` turned clockwise about the vertical by ``deg``."""
    a = math.radians(deg)
    rot = np.eye(4)  # world rotation about +Y (up): clockwise seen from above
    rot[0, 0], rot[0, 2], rot[2, 0], rot[2, 2] = math.cos(a), math.sin(a), -math.sin(a), math.cos(a)
    return view @ rot.T


def bilinear(img, xx, yy):
    h, w = img.shape[:2]
    x0 = np.floor(xx).astype(int)
    y0 = np.floor(yy).astype(int)
    fx, fy = (xx - x0)[..., None], (yy - y0)[..., None]
    ok = (x0 >= 0) & (x0 < w - 1) & (y0 >= 0) & (y0 < h - 1)
    x0c, y0c = np.clip(x0, 0, w - 2), np.clip(y0, 0, h - 2)
    a = img[y0c, x0c]
    b = img[y0c, x0c + 1]
    c = img[y0c + 1, x0c]
    d = img[y0c + 1, x0c + 1]
    out = (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy
    out[~ok] = np.nan
    return out


def seam_figures(layers) -> list[dict]:
    """For each pair of neighbours: mean |difference| of their overlap (both valid), and,
    for scale, the mean |difference| between horizontally adjacent pixels there."""
    out = []
    for i in range(len(layers) - 1):
        a, b = layers[i], layers[i + 1]
        both = ~np.isnan(a[..., 0]) & ~np.isnan(b[..., 0])
        diff = np.abs(a - b)[both].mean()
        grad = np.abs(np.diff(np.nan_to_num(a), axis=1))[both[:, 1:] & both[:, :-1]].mean()
        out.append(
            {"pair": [i, i + 1], "overlap_px": int(both.any(axis=0).sum()), "mean_abs_diff": float(diff),
             "mean_abs_neighbour_step": float(grad)}
        )  # fmt: skip
    return out


def main() -> None:
    from PIL import Image

    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=None, help="scene (default: the committed airport)")
    ap.add_argument("--size", default="640x400")
    ap.add_argument("--out", default=str(ROOT / "docs/img/panorama.png"))
    ap.add_argument("--work", default="/tmp/simplugin-multichannel")
    args = ap.parse_args()
    w, h = (int(x) for x in args.size.split("x"))
    res = run_rig(Path(args.work), scene=args.scene, size=(w, h))
    images = [np.asarray(Image.open(p).convert("RGB")) for p in res["images"]]
    views = [r["channel"]["view"] for r in res["reports"]]
    projs = [r["channel"]["projection"] for r in res["reports"]]
    pano, layers, _az = reproject(images, views, projs)
    Image.fromarray(pano).save(args.out)
    print(json.dumps({"sync": res["sync"], "seams": seam_figures(layers)}, indent=1))
    print(f"panorama: {args.out} ({pano.shape[1]}x{pano.shape[0]})")


if __name__ == "__main__":
    main()
