"""SimClock with a fake wall clock: freeze, rate, slew, jump, holdover, rollovers."""

from __future__ import annotations

from datetime import date, datetime, timedelta, timezone

import pytest

from bus_adapters.updates import DateUpdate, RateUpdate, TimeUpdate, WeatherUpdate
from simplugin.clock import SimClock

UTC = timezone.utc
T0 = datetime(2024, 6, 21, 12, 0, 0, tzinfo=UTC)


def sod(dt: datetime) -> float:
    return dt.hour * 3600 + dt.minute * 60 + dt.second + dt.microsecond / 1e6


def at(dt: datetime, **kw) -> TimeUpdate:
    return TimeUpdate(sod(dt), dt.date(), **kw)


def locked(start=T0, **kw) -> SimClock:
    # these tests are about the slew/jump model at a known rate: the host's, not estimated
    kw.setdefault("rate_source", "host")
    clock = SimClock(start, **kw)
    assert clock.apply(at(start), 0.0) == "jump"
    return clock


def test_free_running_from_start_before_any_message():
    clock = SimClock(T0, rate=2.0)
    r0 = clock.now(100.0)  # the first call anchors the start
    assert r0.utc == T0 and r0.state == "free" and r0.since_update_s is None
    assert clock.now(110.0).utc == T0 + timedelta(seconds=20)


def test_first_time_message_locks_with_a_jump():
    clock = SimClock(datetime(2000, 1, 1, tzinfo=UTC))
    clock.now(0.0)
    assert clock.apply(at(T0), 5.0) == "jump"
    r = clock.now(5.0)
    assert r.utc == T0 and r.state == "locked" and r.jumps == 1


def test_freeze_stops_the_clock_and_unfreeze_resumes():
    clock = locked()
    assert clock.apply(RateUpdate(0.0), 10.0) == "rate"
    frozen = clock.now(10.0).utc
    assert frozen == T0 + timedelta(seconds=10)
    assert clock.now(500.0).utc == frozen
    assert clock.now(500.0).rate == 0.0
    clock.apply(RateUpdate(1.0), 500.0)
    assert clock.now(503.0).utc == frozen + timedelta(seconds=3)


def test_frozen_host_repeating_its_time_keeps_the_clock_still():
    clock = locked()
    clock.apply(RateUpdate(0.0), 0.0)
    for wall in (1.0, 2.0, 2.5):
        clock.apply(at(T0), wall)
        assert clock.now(wall).utc == T0
        assert clock.now(wall).state == "locked"


def test_rate_change_is_continuous():
    clock = locked()
    before = clock.now(10.0).utc
    clock.apply(RateUpdate(60.0), 10.0)
    assert clock.now(10.0).utc == before
    assert clock.now(11.0).utc == before + timedelta(seconds=60)
    assert clock.now(11.0).rate == 60.0


def test_small_forward_error_is_slewed_not_stepped():
    clock = locked()
    # host says +1.5 s more than we think at wall 10
    clock.apply(at(T0 + timedelta(seconds=11.5)), 10.0)
    r = clock.now(10.0)
    assert r.utc == T0 + timedelta(seconds=10)  # no step
    assert r.slewing and r.last_error_s == pytest.approx(1.5)
    # slewing at 10 % of the rate: 1.5 s takes 15 s of wall time
    assert clock.now(17.5).utc == T0 + timedelta(seconds=7.5 * 1.1 + 10)
    done = clock.now(25.0)
    assert done.utc == T0 + timedelta(seconds=25 + 1.5)
    assert not done.slewing


def test_small_backward_error_never_steps_back():
    clock = locked()
    clock.apply(at(T0 + timedelta(seconds=8.5)), 10.0)  # host 1.5 s behind us
    readings = [clock.now(10.0 + i * 0.05).utc for i in range(600)]
    assert all(b >= a for a, b in zip(readings, readings[1:], strict=False))
    assert readings[0] == T0 + timedelta(seconds=10)
    # after 15 s of running at 0.9 the host's timeline is reached: 8.5 + 30
    assert clock.now(40.0).utc == T0 + timedelta(seconds=38.5)


def test_backward_slew_while_frozen_holds_still_instead_of_going_back():
    clock = locked()
    clock.apply(RateUpdate(0.0), 10.0)
    clock.apply(at(T0 + timedelta(seconds=9)), 10.0)  # 1 s behind, frozen
    readings = [clock.now(10.0 + i).utc for i in range(20)]
    assert readings == [T0 + timedelta(seconds=10)] * 20


def test_large_error_jumps_both_ways():
    clock = locked()
    assert clock.apply(at(T0 + timedelta(seconds=30)), 5.0) == "jump"
    assert clock.now(5.0).utc == T0 + timedelta(seconds=30)
    assert clock.apply(at(T0 + timedelta(seconds=2)), 6.0) == "jump"  # host jumped back
    r = clock.now(6.0)
    assert r.utc == T0 + timedelta(seconds=2) and r.jumps == 3


def test_slew_limit_is_configurable():
    clock = locked(slew_limit_s=0.5)
    assert clock.apply(at(T0 + timedelta(seconds=10.8)), 10.0) == "jump"
    clock = locked(slew_limit_s=5.0)
    assert clock.apply(at(T0 + timedelta(seconds=14)), 10.0) == "slew"


def test_slew_limit_grows_with_the_rate_for_transport_jitter():
    clock = locked(slew_limit_real_s=0.1)
    clock.apply(RateUpdate(720.0), 0.0)
    assert clock.slew_limit == pytest.approx(72.0)
    # 5 ms of transport jitter at x720 is 3.6 simulated seconds: slewed, not a jump
    host = T0 + timedelta(seconds=720 * 1.0 + 3.6)
    assert clock.apply(at(host), 1.0) == "slew"


def test_whole_second_messages_do_not_drag_a_finer_clock():
    clock = locked()
    # 1200 carries whole seconds: 12:00:10 means [10, 11). We are at 10.7: no error.
    clock.apply(TimeUpdate(sod(T0) + 10, T0.date(), resolution_s=1.0), 10.7)
    r = clock.now(10.7)
    assert r.last_error_s == 0.0 and not r.slewing


def test_received_stamp_extrapolates_the_queueing_delay():
    clock = locked()
    clock.apply(RateUpdate(100.0), 0.0)
    # host said T0+100 when it arrived at wall 1.0; applied at wall 1.016 (next frame)
    update = at(T0 + timedelta(seconds=100), received=1.0)
    clock.apply(update, 1.016)
    assert clock.now(1.016).last_error_s == pytest.approx(0.0, abs=1e-6)


def test_holdover_after_silence_and_recovery():
    clock = locked(holdover_s=3.0)
    assert clock.now(2.9).state == "locked"
    r = clock.now(3.5)
    assert r.state == "holdover" and r.since_update_s == pytest.approx(3.5)
    assert r.utc == T0 + timedelta(seconds=3.5)  # keeps running at the last rate
    clock.apply(at(T0 + timedelta(seconds=10.4)), 10.0)
    r = clock.now(10.0)
    assert r.state == "locked" and r.slewing  # 0.4 s: recovered by slewing
    assert clock.apply(at(T0 + timedelta(seconds=60)), 20.0) == "jump"  # or by a jump


def test_rate_messages_do_not_count_as_time_messages_for_holdover():
    clock = locked(holdover_s=3.0)
    for wall in (1.0, 2.0, 3.0, 4.0):
        clock.apply(RateUpdate(1.0), wall)
    assert clock.now(4.0).state == "holdover"


def test_midnight_rollover_by_running_and_by_a_dateless_message():
    start = datetime(2024, 3, 9, 23, 59, 59, tzinfo=UTC)
    clock = locked(start)
    assert clock.now(2.0).utc == datetime(2024, 3, 10, 0, 0, 1, tzinfo=UTC)
    # a time message without a date (CAN 1200/200) just after midnight lands on the new day
    assert clock.apply(TimeUpdate(1.5), 2.0) == "slew"
    assert clock.now(2.0).date == date(2024, 3, 10)
    # and one just before midnight, arriving late, stays on the old day (no 24 h jump)
    clock2 = locked(start)
    assert clock2.apply(TimeUpdate(86399.5), 1.0) == "slew"
    assert clock2.now(1.0).date == date(2024, 3, 10)


def test_year_rollover():
    start = datetime(2023, 12, 31, 23, 59, 58, tzinfo=UTC)
    clock = locked(start)
    clock.apply(RateUpdate(10.0), 0.0)
    assert clock.now(1.0).utc == datetime(2024, 1, 1, 0, 0, 8, tzinfo=UTC)
    clock.apply(TimeUpdate(8.2), 1.0)  # dateless, on the new year's day
    assert clock.now(1.0).date == date(2024, 1, 1)
    assert clock.now(1.0).jumps == 1


def test_leap_day():
    clock = locked(datetime(2024, 2, 28, 23, 59, 59, tzinfo=UTC))
    assert clock.now(1.5).date == date(2024, 2, 29)


def test_date_message_moves_the_date_but_not_at_the_midnight_race():
    clock = locked(datetime(2024, 3, 9, 23, 59, 58, tzinfo=UTC))
    # 1206 already says the 10th while 1200 still says 23:59:58: the roll is coming
    assert clock.apply(DateUpdate(date(2024, 3, 10)), 0.5) == "ignored"
    assert clock.now(0.5).date == date(2024, 3, 9)
    # a date really different: the clock moves, time of day kept
    assert clock.apply(DateUpdate(date(2025, 7, 1)), 1.0) == "date"
    assert clock.now(1.0).utc == datetime(2025, 7, 1, 23, 59, 59, tzinfo=UTC)


def test_stale_date_message_just_after_midnight_is_ignored():
    # 1200 has rolled to 00:00:01 on the 10th, but a 1206 sent before the roll (still
    # the 9th) arrives late: the clock must not jump back a day (issue 17).
    clock = locked(datetime(2024, 3, 10, 0, 0, 1, tzinfo=UTC))
    assert clock.apply(DateUpdate(date(2024, 3, 9)), 0.5) == "ignored"
    assert clock.now(0.5).date == date(2024, 3, 10)
    # Outside the race window a date a day back is a real change: it moves.
    clock = locked(datetime(2024, 3, 10, 0, 5, 0, tzinfo=UTC))
    assert clock.apply(DateUpdate(date(2024, 3, 9)), 0.5) == "date"
    assert clock.now(0.5).date == date(2024, 3, 9)


def test_other_updates_are_ignored():
    clock = locked()
    assert clock.apply(WeatherUpdate(condition="rain"), 1.0) == "ignored"
    assert clock.now(1.0).utc == T0 + timedelta(seconds=1)


def test_reading_is_monotonic_through_many_small_corrections():
    clock = locked()
    clock.apply(RateUpdate(30.0), 0.0)
    last = clock.now(0.0).utc
    wall = 0.0
    for i in range(2000):
        wall += 0.016
        if i % 6 == 0:  # host messages with +-0.8 s of noise
            noise = ((i * 7919) % 17 - 8) / 10.0
            clock.apply(at(T0 + timedelta(seconds=30 * wall + noise)), wall)
        now = clock.now(wall).utc
        assert now >= last
        last = now
    assert clock.now(wall).jumps == 1


def test_bad_arguments():
    with pytest.raises(ValueError):
        SimClock(datetime(2024, 1, 1))  # naive
    with pytest.raises(ValueError):
        SimClock(T0, rate=-1.0)
    with pytest.raises(ValueError):
        SimClock(T0, holdover_s=0.0)


def test_a_received_stamp_from_another_clock_is_not_trusted():
    clock = locked()
    # stamped 1e6 s away from the wall clock passed in: taken as fresh, not extrapolated
    clock.apply(at(T0 + timedelta(seconds=10.5), received=-1e6), 10.0)
    r = clock.now(10.0)
    assert r.last_error_s == pytest.approx(0.5) and r.jumps == 1
