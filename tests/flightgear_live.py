"""FlightGear itself on a pty pair, end to end: a live check run by hand, not part of the suite
(its file name does not match ``test_*.py``, so ``pytest`` collects it only when named).

It needs FlightGear installed (``fgfs`` on PATH or ``/usr/games/fgfs``: Debian's
``apt-get install flightgear``, about 1.8 GB; it fails saying so otherwise). It also needs Xvfb and ``dbus-run-session`` (fgfs aborts without a D-Bus session bus), and a
writable ``FG_ROOT`` (``$FG_ROOT``, default ``/usr/share/games/flightgear``): FlightGear reads
generic-protocol files only from ``FG_ROOT/Protocol``, so the test installs ``simplugin.xml``
there (``simplugin flightgear-protocol --install``); the add-on goes to a temporary folder.

What it does: starts fgfs (UFO at PHNL, the Debian package's own scenery; 320x240 under
Xvfb, with the scene's drawing masked off so that llvmpipe keeps up; start 2024-05-01
04:20:00 UTC, a METAR of 600 m in fog) with the options of
docs/flightgear.md on one end of a pty pair (bridged to a second pair), reads the other end
with simplugin's serial source, and, through FlightGear's property server on 127.0.0.1
(``--telnet``), freezes its clock for 8 s and resumes it. It checks: RMC's time and date
lock the clock; the add-on's ``$PSIMW``/``$PSIMT``/``$WIMDA`` arrive with checksums the
decoder accepts; the weather decodes as fog at about 600 m; the rate estimated from RMC alone
reads 0 once the clock is frozen and 1 again after, with no jump after the lock. Start-up
takes 1-2 minutes on a loaded 2-core machine (llvmpipe).

    .venv/bin/python -m pytest -q tests/flightgear_live.py -s
"""

from __future__ import annotations

import os
import select
import shutil
import signal
import socket
import subprocess
import threading
import time
import tty
from datetime import date, datetime, timezone
from pathlib import Path

import pytest

FGFS = shutil.which("fgfs") or ("/usr/games/fgfs" if os.path.exists("/usr/games/fgfs") else None)
FG_ROOT = Path(os.environ.get("FG_ROOT", "/usr/share/games/flightgear"))
TELNET_PORT = 5401
START = datetime(2024, 5, 1, 4, 20, 0, tzinfo=timezone.utc)


def _bridge(src: int, dst: int, log: list[bytes], stop: threading.Event) -> None:
    while not stop.is_set():
        if select.select([src], [], [], 0.2)[0]:
            try:
                data = os.read(src, 4096)
            except OSError:
                return
            log.append(data)
            os.write(dst, data)


def _telnet(command: str) -> None:
    with socket.create_connection(("127.0.0.1", TELNET_PORT), timeout=5) as s:
        s.sendall((command + "\r\n").encode())
        time.sleep(0.2)


def _fgfs(tmp_path: Path, port: str, addon: Path, display: str) -> subprocess.Popen:
    if shutil.which("dbus-run-session") is None:
        pytest.fail("fgfs needs a D-Bus session bus: dbus-run-session is not installed")
    assert FGFS is not None
    home = tmp_path / "fghome"
    home.mkdir()
    runtime = tmp_path / "xdg"
    runtime.mkdir(mode=0o700)
    cmd = [
        "dbus-run-session", "--", FGFS, f"--fg-root={FG_ROOT}", "--aircraft=ufo",
        "--airport=PHNL", "--disable-sound", "--disable-terrasync",
        "--disable-real-weather-fetch", "--geometry=320x240", "--disable-splash-screen",
        "--disable-ai-traffic", "--disable-random-objects", "--fog-fastest",
        "--start-date-gmt=2024:05:01:04:20:00", "--visibility=600",
        "--metar=XXXX 012345Z 27010KT 0600 FG OVC005 09/09 Q1013",
        # llvmpipe: without these a frame takes seconds and the outputs stall
        "--prop:/sim/rendering/draw-mask/terrain=0", "--prop:/sim/rendering/draw-mask/models=0",
        "--prop:/sim/rendering/draw-mask/aircraft=0", "--prop:/sim/rendering/draw-mask/clouds=0",
        "--prop:/sim/rendering/random-vegetation=0", "--prop:/sim/rendering/random-buildings=0",
        f"--telnet=socket,bi,5,127.0.0.1,{TELNET_PORT},tcp",
        f"--addon={addon}",
        f"--nmea=serial,out,1,{port},4800",
        f"--generic=serial,out,1,{port},4800,simplugin",
    ]  # fmt: skip
    env = dict(os.environ, DISPLAY=display, FG_HOME=str(home), XDG_RUNTIME_DIR=str(runtime))
    log = open(tmp_path / "fgfs.log", "w")  # noqa: SIM115 - open for the process's life
    # its own process group: dbus-run-session, its bus and fgfs are ended together
    return subprocess.Popen(
        cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )


def _end(proc: subprocess.Popen) -> None:
    """End ``proc``'s process group (fgfs and its D-Bus session with it)."""
    for sig, wait in ((signal.SIGTERM, 15.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
        except subprocess.TimeoutExpired:
            continue
        time.sleep(0.5)  # the group's other members


def first_text(times) -> str:
    u = times[0][1]
    h, rem = divmod(int(u.seconds), 3600)
    return f"{u.date} {h:02d}:{rem // 60:02d}:{rem % 60:02d}"


def test_flightgear_for_real_on_a_pty_pair(tmp_path):
    from xvfb import start_xvfb

    from bus_adapters import open_source
    from bus_adapters.updates import RateUpdate, TimeUpdate, WeatherUpdate
    from simplugin import flightgear
    from simplugin.clock import SimClock

    if FGFS is None:
        pytest.fail("FlightGear is not installed (fgfs): apt-get install flightgear")
    if not os.access(FG_ROOT / "Protocol", os.W_OK):
        pytest.fail(f"{FG_ROOT}/Protocol is not writable: cannot install simplugin.xml")
    written = flightgear.install(FG_ROOT, tmp_path / "addon", force=True)
    addon = written[1].parent
    xvfb, display = start_xvfb("800x600x24")
    fg_master, fg_slave = os.openpty()
    ig_master, ig_slave = os.openpty()
    for fd in (fg_slave, ig_slave):
        tty.setraw(fd)
    stop, raw = threading.Event(), []
    bridge = threading.Thread(target=_bridge, args=(fg_master, ig_master, raw, stop), daemon=True)
    bridge.start()
    fg = _fgfs(tmp_path, os.ttyname(fg_slave), addon, display)
    clock = SimClock(datetime(2024, 1, 1, tzinfo=timezone.utc), rate_source="estimate")
    times, rates, weather, events = [], [], [], {}
    try:
        with open_source(f"serial://{os.ttyname(ig_slave)}?baud=4800") as src:

            def pump(until: float) -> None:
                while time.perf_counter() < until:
                    assert fg.poll() is None, (tmp_path / "fgfs.log").read_text()[-3000:]
                    for u in src.poll():
                        if isinstance(u, TimeUpdate):
                            clock.apply(u, time.perf_counter())
                            times.append((time.perf_counter(), u))
                        elif isinstance(u, RateUpdate):
                            rates.append((time.perf_counter(), u.rate))
                        elif isinstance(u, WeatherUpdate):
                            weather.append(u)
                    r = clock.now(time.perf_counter())
                    events.setdefault("reading", []).append((time.perf_counter(), r))
                    time.sleep(0.05)

            deadline = time.perf_counter() + 300.0
            while not times and time.perf_counter() < deadline:
                pump(time.perf_counter() + 1.0)
            assert times, "no RMC from FlightGear in 300 s"
            pump(time.perf_counter() + 10.0)  # running
            events["freeze"] = time.perf_counter()
            _telnet("set /sim/freeze/clock 1")
            _telnet("set /sim/freeze/master 1")
            pump(time.perf_counter() + 8.0)
            events["resume"] = time.perf_counter()
            _telnet("set /sim/freeze/master 0")
            _telnet("set /sim/freeze/clock 0")
            pump(time.perf_counter() + 8.0)
            counters = src.counters
    finally:
        _end(fg)
        stop.set()
        bridge.join(2)
        xvfb.terminate()
        for fd in (fg_master, fg_slave, ig_master, ig_slave):
            os.close(fd)
        (tmp_path / "link.nmea").write_bytes(b"".join(raw))
        print(f"fgfs log and the link's bytes: {tmp_path}")

    print(
        f"first RMC {first_text(times)}; {len(times)} time messages; rejects {counters.rejects};"
        f" field rejects {counters.field_rejects}; last weather {weather[-1] if weather else None}"
    )
    # the time: RMC's date and a time of day after the start (FlightGear ran on since)
    first = times[0][1]
    assert first.date == date(2024, 5, 1)
    assert 4 * 3600 + 20 * 60 <= first.seconds < 4 * 3600 + 40 * 60
    # the add-on's sentences: checksummed (none rejected as bad), decoded
    assert "bad_checksum" not in counters.rejects, counters.rejects
    assert rates and rates[0][1] == pytest.approx(1.0)
    fog = [w for w in weather if w.condition == "fog"]
    assert fog and 400.0 <= fog[-1].visibility_m <= 800.0, weather[-3:]
    assert any(w.pressure_hpa is not None for w in weather)  # $WIMDA
    # the clock from RMC alone: frozen with FlightGear, running again after, no jump
    readings = events["reading"]
    frozen = [w for w, r in readings if events["freeze"] <= w < events["resume"] and r.rate == 0]
    assert frozen, "the estimated rate never read 0 while FlightGear was frozen"
    print(f"rate 0 {frozen[0] - events['freeze']:.2f} s after the freeze command")
    assert frozen[0] - events["freeze"] <= 4.0  # 2 s, plus FlightGear's own frame latency
    assert readings[-1][1].rate == 1.0
    assert readings[-1][1].jumps == 1  # the lock only
    host_frozen = [r for w, r in rates if events["freeze"] + 2 <= w < events["resume"]]
    assert host_frozen and set(host_frozen) == {0.0}  # the add-on's $PSIMT said so too
