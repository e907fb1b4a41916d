"""How long ``TimeSource.poll()`` takes on the render thread, worst case, under load.

    python bench/bench_poll.py [--seconds 3] [--load 2] [--switch-ms 5,1]

A 100 Hz "frame loop" on the main thread calls ``poll()`` on a source whose reader thread
is kept busy, and times every call with ``time.perf_counter``. The scenarios:

* ``serial-pty``: NMEA over a real pty pair, written by another process as fast as the pty
  takes it (ZDA and MDA sentences), read and decoded by the serial source's reader thread;
* ``can-flood``: CANaerospace time frames on a python-can virtual bus, sent by a thread in
  this process as fast as it can (the reader thread decodes every one);
* ``replay``: a 200,000-sentence NMEA recording replayed at ``speed=0``;
* ``idle``: ``none`` (nothing to pop: the floor).

each with no other load and with ``--load`` busy-looping processes beside it (at this
process's nice level, so that they compete with it and not with the rest of the machine),
and each for every ``--switch-ms`` (CPython's thread switch interval, ``sys.setswitchinterval``:
5 ms is the default; a thread that holds the GIL keeps it that long before the waiting
one gets it, so a busy reader thread can hold the render thread for that long).

It prints, per case, polls, updates popped, and the poll time's median, p99, p99.9 and
maximum in milliseconds, how many polls took longer than 1 ms and than a 10 ms frame, and
``late``: how long after its frame's start each poll had returned (p99 and maximum), which
adds the wait for the GIL and the CPU after the frame's sleep to the poll itself.
``--json`` prints them as JSON lines. Nothing here is a pass/fail test.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import tty
from datetime import date
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import can  # noqa: E402

from bus_adapters import open_source  # noqa: E402
from bus_adapters.canaerospace import CanAerospaceProfile  # noqa: E402
from bus_adapters.nmea import encode_mda, encode_zda  # noqa: E402

WRITER = r"""
import os, sys
fd = int(sys.argv[1])
lines = sys.stdin.buffer.read()
while True:
    view = memoryview(lines)
    while view:
        try:
            n = os.write(fd, view[:4096])
        except OSError:
            sys.exit(0)
        view = view[n:]
"""


def nmea_block(n: int) -> bytes:
    out = []
    for i in range(n):
        out.append(encode_zda(float(i % 86400) + 0.25, date(2024, 6, 21)))
        if i % 10 == 0:
            out.append(encode_mda(15.0, 1013.2, 270.0, 5.0))
    return ("\r\n".join(out) + "\r\n").encode()


def frame_loop(
    source, seconds: float, period: float = 0.01
) -> tuple[list[float], list[float], int]:
    """(poll durations, lateness of each poll's end after its frame's start time, popped)."""
    times: list[float] = []
    late: list[float] = []
    popped = 0
    end = time.perf_counter() + seconds
    nxt = time.perf_counter()
    while True:
        t0 = time.perf_counter()
        popped += len(source.poll())
        t1 = time.perf_counter()
        times.append(t1 - t0)
        late.append(max(0.0, t1 - nxt))
        if t0 >= end:
            break
        nxt += period
        if nxt < t1:  # a frame missed: start again from now, as a paced loop does
            nxt = t1
        time.sleep(max(0.0, nxt - time.perf_counter()))
    return times, late, popped


def stats(times: list[float]) -> dict:
    s = sorted(times)
    n = len(s)

    def q(p: float) -> float:
        return s[min(n - 1, int(p * n))] * 1e3

    return {
        "polls": n,
        "median_ms": round(q(0.5), 4),
        "p99_ms": round(q(0.99), 3),
        "p999_ms": round(q(0.999), 3),
        "max_ms": round(s[-1] * 1e3, 3),
        "over_1ms": sum(1 for t in s if t > 1e-3),
        "over_10ms": sum(1 for t in s if t > 1e-2),
    }


def run_serial(seconds: float) -> tuple[list[float], list[float], int]:
    master, slave = os.openpty()
    tty.setraw(slave)
    writer = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(master)],
        stdin=subprocess.PIPE,
        pass_fds=(master,),
    )
    assert writer.stdin is not None
    writer.stdin.write(nmea_block(2000))
    writer.stdin.close()
    try:
        with open_source(f"serial://{os.ttyname(slave)}?baud=115200", flush_on_open=False) as src:
            return frame_loop(src, seconds)
    finally:
        writer.kill()
        writer.wait()
        os.close(master)
        os.close(slave)


def run_can(seconds: float) -> tuple[list[float], list[float], int]:
    channel = f"bench-poll-{os.getpid()}"
    profile = CanAerospaceProfile(node_id=1)
    stop = threading.Event()

    def flood():
        with can.Bus(interface="virtual", channel=channel, ignore_config=True) as bus:
            i = 0
            while not stop.is_set():
                fid, data = profile.encode("time_of_day", i, value=float(i % 86400))
                bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
                i += 1
                if i % 200 == 0:
                    time.sleep(0)  # let the others run, as a real sender would

    with open_source(f"can://virtual/{channel}") as src:
        thread = threading.Thread(target=flood, daemon=True)
        thread.start()
        try:
            return frame_loop(src, seconds)
        finally:
            stop.set()
            thread.join(2)


def run_replay(seconds: float, path: Path) -> tuple[list[float], list[float], int]:
    with open_source(f"replay://{path}?speed=0&loop=true") as src:
        return frame_loop(src, seconds)


def run_idle(seconds: float) -> tuple[list[float], list[float], int]:
    with open_source("none") as src:
        return frame_loop(src, seconds)


def start_load(n: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="per case (3)")
    ap.add_argument("--load", type=int, default=2, help="busy processes in the loaded cases (2)")
    ap.add_argument("--switch-ms", default="5,1", help="switch intervals to try, ms (5,1)")
    ap.add_argument("--scenarios", default="idle,serial-pty,can-flood,replay")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "big.nmea"
        rec.write_bytes(nmea_block(200_000))
        runners = {
            "idle": run_idle,
            "serial-pty": run_serial,
            "can-flood": run_can,
            "replay": lambda s: run_replay(s, rec),
        }
        print(
            f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, nice {os.nice(0)}; "
            f"{args.seconds:g} s per case, 100 Hz polls",
            file=sys.stderr,
        )
        if not args.json:
            print(
                f"{'scenario':<11} {'load':>4} {'switch':>6} {'polls':>6} {'updates':>8} "
                f"{'median':>8} {'p99':>7} {'p99.9':>7} {'max':>7} {'>1ms':>5} {'>10ms':>6}"
            )
        default_switch = sys.getswitchinterval()
        for name in args.scenarios.split(","):
            for load in (0, args.load):
                for switch_ms in (float(x) for x in args.switch_ms.split(",")):
                    sys.setswitchinterval(switch_ms / 1e3)
                    procs = start_load(load) if load else []
                    try:
                        times, late, popped = runners[name](args.seconds)
                    finally:
                        for p in procs:
                            p.kill()
                            p.wait()
                        sys.setswitchinterval(default_switch)
                    st = stats(times)
                    row = {"scenario": name, "load": load, "switch_ms": switch_ms, **st}
                    row["updates"] = popped
                    row["late_p99_ms"] = stats(late)["p99_ms"]
                    row["late_max_ms"] = stats(late)["max_ms"]
                    if args.json:
                        print(json.dumps(row), flush=True)
                    else:
                        print(
                            f"{name:<11} {load:>4} {switch_ms:>4g}ms {st['polls']:>6} "
                            f"{popped:>8} {st['median_ms']:>8.4f} {st['p99_ms']:>7.3f} "
                            f"{st['p999_ms']:>7.3f} {st['max_ms']:>7.3f} {st['over_1ms']:>5} "
                            f"{st['over_10ms']:>6} {row['late_p99_ms']:>7.3f} "
                            f"{row['late_max_ms']:>7.3f}",
                            flush=True,
                        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
