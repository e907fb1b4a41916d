"""A host that sends no rate (stock FlightGear: RMC once a second, whole seconds).

The synthetic host is a function: simulated time as a function of wall time, sampled once a
(real) second at a phase that does not line up with its seconds, truncated to the whole
second (RMC ``hhmmss``). The clock is read at 60 frames a second against a fake wall clock,
and each scenario asserts the number of jumps and the clock error (clock minus host).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone

import pytest

from bus_adapters.updates import TimeUpdate
from simplugin.clock import SimClock

UTC = timezone.utc
T0 = datetime(2024, 5, 1, 4, 20, 0, tzinfo=UTC)
FPS = 60.0


def piecewise(*segments):
    """Host time (s since T0) at wall ``w``: ``segments`` = (from_wall, rate[, step_s])."""

    def host(w: float) -> float:
        t, w0, rate = 0.0, 0.0, 1.0
        for start, r, *step in segments:
            if w < start:
                break
            t += rate * (start - w0)
            t += step[0] if step else 0.0
            w0, rate = start, r
        return t + rate * (w - w0)

    return host


@dataclass
class Run:
    walls: list
    errors: list  # clock minus host at each frame, simulated seconds
    rates: list
    states: list
    jumps: list  # wall time of each jump
    clock: SimClock

    def max_abs_error(self, w0: float, w1: float = math.inf) -> float:
        return max(abs(e) for w, e in zip(self.walls, self.errors, strict=True) if w0 <= w < w1)

    def jumps_in(self, w0: float, w1: float = math.inf) -> int:
        return sum(1 for w in self.jumps if w0 <= w < w1)

    def first(self, w0: float, pred) -> float:
        for w, r, s in zip(self.walls, self.rates, self.states, strict=True):
            if w >= w0 and pred(r, s):
                return w
        return math.inf


def run(host, duration=60.0, phase=0.37, silent=(), clock=None, shift=None, **kw) -> Run:
    """``shift``: {message index: seconds} moves single messages (transport jitter), or a
    callable(index) -> seconds for all of them."""
    clock = clock or SimClock(T0 - timedelta(hours=3), **kw)
    move = shift if callable(shift) else (lambda k: (shift or {}).get(k, 0.0))
    msgs = [k + phase + move(k) for k in range(int(duration) + 1)]
    msgs = [w for w in msgs if not any(a <= w < b for a, b in silent)]
    out = Run([], [], [], [], [], clock)
    clock.now(0.0)
    i = 0
    for f in range(int(duration * FPS)):
        wall = f / FPS
        while i < len(msgs) and msgs[i] <= wall:
            utc = T0 + timedelta(seconds=math.floor(host(msgs[i])))
            sod = utc.hour * 3600 + utc.minute * 60 + utc.second
            u = TimeUpdate(float(sod), utc.date(), 1.0, received=msgs[i])
            if clock.apply(u, wall) == "jump":
                out.jumps.append(wall)
            i += 1
        r = clock.now(wall)
        truth = T0 + timedelta(seconds=host(wall))
        out.walls.append(wall)
        out.errors.append((r.utc - truth).total_seconds())
        out.rates.append(r.rate)
        out.states.append(r.state)
    return out


def test_steady_1x_locks_once_and_stays_within_the_whole_second():
    r = run(piecewise())
    assert len(r.jumps) == 1  # the lock
    assert r.max_abs_error(3.0) < 1.0
    assert set(r.rates[-600:]) == {1.0}


FREEZES = [(f, ph) for f in (20.02, 20.3, 20.55, 20.9) for ph in (0.05, 0.37, 0.95)]


@pytest.mark.parametrize("freeze,phase", FREEZES)
def test_frozen_host_freezes_within_2s_and_resumes_without_a_jump(freeze, phase):
    host = piecewise((freeze, 0.0), (freeze + 20.0, 1.0))
    r = run(host, phase=phase)
    frozen_at = r.first(freeze, lambda rate, s: rate == 0.0)
    # whole seconds once a second: the freeze shows first as a repeated second, at worst
    # 2 s after the freeze (the message before it just missed it); the clock stops on it
    # (a provisional freeze the next message confirms)
    repeat = next(
        k + phase
        for k in range(1, 60)
        if k + phase > freeze and math.floor(host(k + phase)) == math.floor(host(k - 1 + phase))
    )
    assert frozen_at - repeat <= 1.5 / FPS
    assert frozen_at - freeze <= 2.0 + 1.5 / FPS
    resumed_at = r.first(freeze + 20.0, lambda rate, s: rate == 1.0)
    assert resumed_at - (freeze + 20.0) <= 2.0 + 1.5 / FPS  # the first second on
    assert r.clock.estimator.false_holds == 0
    assert len(r.jumps) == 1  # only the lock: no jump at the freeze or at the resume
    assert r.max_abs_error(frozen_at, freeze + 20.0) <= 2.05  # frozen, ahead by its run-on
    assert r.max_abs_error(freeze + 25.0) < 1.0
    # frozen means still: the reading does not move while the rate reads 0
    still = [
        e
        for w, e, rate in zip(r.walls, r.errors, r.rates, strict=True)
        if frozen_at <= w < freeze + 20
    ]
    assert max(still) - min(still) < 1e-6


@pytest.mark.parametrize("phase", [0.05, 0.37, 0.93])
def test_10x_is_followed_with_at_most_one_jump_at_each_change(phase):
    r = run(piecewise((20.2, 10.0), (40.2, 1.0)), phase=phase)
    assert r.jumps_in(0, 20.2) == 1
    assert r.jumps_in(20.2, 40.2) <= 1
    assert r.jumps_in(40.2, 60.0) <= 1
    assert set(r.rates[int(25 * FPS) : int(40 * FPS)]) == {10.0}
    assert r.max_abs_error(24.0, 40.2) <= 1.5  # 10x with whole-second messages
    assert r.max_abs_error(45.0) < 1.0


def test_a_running_host_that_repeats_a_second_by_jitter_is_not_frozen_for_long():
    """1x, its fraction 0.02 s past the whole second at each message; message 10 comes
    0.05 s early and repeats second 9: read as a freeze at once, withdrawn by the next
    message (second 11), slewed back with no jump."""
    r = run(piecewise(), phase=0.02, shift={10: -0.05})
    assert r.clock.estimator.false_holds == 1
    stalled = [w for w, rate in zip(r.walls, r.rates, strict=True) if rate == 0.0]
    assert stalled and min(stalled) >= 9.97 and max(stalled) < 11.02 + 1.5 / FPS
    assert len(r.jumps) == 1  # the lock only
    assert r.max_abs_error(3.0) <= 1.1  # behind by the stall, at most
    assert r.max_abs_error(30.0) < 1.0
    assert set(r.rates[int(12 * FPS) :]) == {1.0}


def test_jittered_stamps_do_not_jump_or_drift():
    """1x with every stamp moved by up to +-50 ms (seeded): no jump after the lock, the
    error stays within the whole second (plus a withdrawn freeze's stall)."""
    import random

    rnd = random.Random(15)
    offsets = [rnd.uniform(-0.05, 0.05) for _ in range(61)]
    for phase in (0.01, 0.03, 0.5):
        r = run(piecewise(), phase=phase, shift=lambda k: offsets[k])
        assert len(r.jumps) == 1, phase
        assert r.max_abs_error(3.0) <= 1.15, phase


def test_step_plus_1s_is_slewed():
    r = run(piecewise((20.5, 1.0, 1.0)), duration=50.0)
    assert len(r.jumps) == 1
    assert r.max_abs_error(36.0) < 0.6
    assert set(r.rates[int(3 * FPS) :]) == {1.0}


def test_jump_plus_1h_jumps_once():
    r = run(piecewise((20.5, 1.0, 3600.0)))
    assert len(r.jumps) == 2 and 20.5 <= r.jumps[1] <= 22.0
    assert r.max_abs_error(23.0) < 1.0
    assert set(r.rates[int(23 * FPS) :]) == {1.0}


def test_host_lost_holds_over_and_relocks_without_a_jump():
    r = run(piecewise(), silent=[(20.0, 32.0)])
    assert "holdover" in r.states[int(25 * FPS) : int(32 * FPS)]
    assert r.states[-1] == "locked"
    assert len(r.jumps) == 1
    assert r.max_abs_error(3.0) < 1.0


def test_host_restarted_at_another_time_relocks_with_one_jump():
    # FlightGear killed at 20 s and restarted: it comes back 10 min earlier
    r = run(piecewise((30.0, 1.0, -600.0 - 10.0)), silent=[(20.0, 33.0)])
    assert len(r.jumps) == 2
    assert r.max_abs_error(36.0) < 1.0


def test_host_rate_wins_over_the_estimate_in_auto_mode():
    from bus_adapters.updates import RateUpdate

    clock = SimClock(T0, rate_source="auto")
    clock.apply(RateUpdate(1.0), 0.0)
    r = run(piecewise((20.1, 0.0)), clock=clock, duration=30.0)
    assert r.rates[-1] == 1.0  # the host said 1x; its frozen messages are a slew, not a rate
    assert r.clock.now(30.0).rate_source == "host"


def test_link_latency_offset_is_added():
    a = SimClock(T0, rate_source="host")
    b = SimClock(T0, rate_source="host", latency_s=0.25)
    for c in (a, b):
        c.apply(TimeUpdate(15600.0, T0.date(), 0.0), 10.0)
    assert (b.now(10.0).utc - a.now(10.0).utc).total_seconds() == pytest.approx(0.25)


# ---- the same host on a real pty pair, through the serial source -----------------------


def rmc(utc: datetime) -> str:
    from bus_adapters.nmea import sentence

    return sentence(f"GPRMC,{utc:%H%M%S},A,4806.5440,N,01634.5347,E,0.0,0.0,{utc:%d%m%y},6.0,E,A")


def test_rmc_only_host_on_a_pty_freezes_and_resumes_without_a_jump():
    """A host thread writes whole-second RMC (no rate) 4 times a second on a pty; the
    serial source reads it, the clock follows: running, frozen 3 s, running again."""
    import os
    import threading
    import time

    from bus_adapters import open_source
    from simplugin.settings import Settings

    master, slave = os.openpty()
    stop = threading.Event()
    t_start = time.perf_counter()
    host = piecewise((2.0, 0.0), (5.0, 1.0))

    def write():
        while not stop.is_set():
            w = time.perf_counter() - t_start
            os.write(master, (rmc(T0 + timedelta(seconds=math.floor(host(w)))) + "\r\n").encode())
            stop.wait(0.25)

    settings = Settings().override({"clock.rate_window_s": 4.0, "clock.latency_s": 0.0})
    source = open_source(f"serial://{os.ttyname(slave)}?holdover_s=3")
    assert source.clock_options == {"holdover_s": 3}
    clock = SimClock.from_settings(T0 - timedelta(hours=1), settings.clock, source.clock_options)
    assert clock.estimator.window_s == 4.0 and clock.holdover_s == 3.0
    writer = threading.Thread(target=write, daemon=True)
    writer.start()
    rates, errors = [], []
    try:
        while (w := time.perf_counter() - t_start) < 9.0:
            for u in source.poll():
                clock.apply(u, time.perf_counter())
            r = clock.now(time.perf_counter())
            rates.append((w, r.rate))
            errors.append((w, (r.utc - (T0 + timedelta(seconds=host(w)))).total_seconds()))
            time.sleep(1 / 60)
    finally:
        stop.set()
        writer.join(2)
        source.close()
        os.close(master)
        os.close(slave)
    r = clock.now(time.perf_counter())
    assert r.jumps == 1  # the lock only
    zero = [w for w, rate in rates if rate == 0.0]
    assert zero and 2.0 < zero[0] <= 2.0 + 3.0
    assert rates[-1][1] == 1.0
    assert max(abs(e) for w, e in errors if w > 1.0) <= 2.1
    assert max(abs(e) for w, e in errors if w > 8.0) < 1.0


def test_a_batch_that_waited_applies_its_rate_before_its_time():
    """The first poll after a slow start holds ZDA and $PSIMT 0 of a frozen host, received
    0.5 s ago: applied rate first, the time is not extrapolated at the old rate."""
    from bus_adapters.updates import RateUpdate
    from simplugin.clock import rates_first

    batch = [TimeUpdate(15600.0, T0.date(), 0.01, received=10.0), RateUpdate(0.0, received=10.0)]
    for order, ahead in ((batch, 0.5), (rates_first(batch), 0.0)):
        clock = SimClock(T0 - timedelta(hours=1))
        for u in order:
            clock.apply(u, 10.5)
        err = (clock.now(20.0).utc - T0).total_seconds()
        assert err == pytest.approx(ahead, abs=1e-6)
    assert rates_first(batch)[0] is batch[1] and rates_first(batch[:1]) == batch[:1]


@pytest.mark.parametrize("stall_s", [0.0, 0.35])
def test_a_long_frame_across_the_hosts_start_leaves_no_error_to_slew(stall_s):
    """A host frozen at T0 starts its clock (ZDA and $PSIMT at 10 Hz) while a frame takes
    ``stall_s`` (a layer's first draw, a compile): the loop's next poll holds the frozen
    host's last messages and the first of the running one. Each update is applied at its
    reader thread's stamp (Simulation._apply), so the clock is the host's from the frame
    after the stall on; applied all at the poll's wall time, the frozen host's messages
    were taken on at the new rate and 0.1-0.3 s was slewed away over 1-3 s (a rig's
    channels 1.4-2.9 frames apart, tests/test_multichannel.py)."""
    from bus_adapters.updates import RateUpdate
    from simplugin.scene.testscene import build_test_scene
    from simplugin.settings import Settings
    from simplugin.simulation import Simulation

    start, frame = 1.0, 0.02
    msgs = []  # (received, update): the host's time, then its rate, every 0.1 s
    for k in range(30):
        t = 0.1 * k + 0.003
        host = (T0 - datetime(2024, 5, 1, tzinfo=UTC)).total_seconds() + max(0.0, t - start)
        msgs.append((t, TimeUpdate(host, T0.date(), 0.0, received=t)))
        msgs.append((t, RateUpdate(1.0 if t >= start else 0.0, received=t)))

    class Host:
        wall = 0.0

        def poll(self):
            out = [u for r, u in msgs if r <= self.wall]
            del msgs[: len(out)]
            return out

    src = Host()
    sim = Simulation(Settings(), build_test_scene().airport, src, wall=0.0)
    wall, errors = 0.0, []
    while wall < 2.9:
        src.wall = wall
        tick = sim.step(wall)
        truth = T0 + timedelta(seconds=max(0.0, wall - start))
        errors.append((wall, (tick.reading.utc - truth).total_seconds()))
        wall += max(stall_s, frame) if start - 0.15 <= wall < start - 0.15 + frame else frame
    late = [abs(e) for w, e in errors if w > start + 0.5]
    assert max(late) < 1e-3, max(late)
