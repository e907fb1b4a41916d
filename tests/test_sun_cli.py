"""``simplugin sun`` on the command line."""

from __future__ import annotations

import json
import subprocess
import sys
from datetime import datetime

import pytest

from simplugin.cli import main


def _run(capsys, *argv) -> tuple[int, str, str]:
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse errors
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_sun_json_loww_midsummer(capsys):
    rc, out, _ = _run(capsys, "sun", "--lat", "48.1103", "--lon", "16.5697",
                      "--date", "2024-06-21", "--json")  # fmt: skip
    assert rc == 0
    d = json.loads(out)
    for key in ("sunrise", "sunset", "t2", "t4", "t6", "t7", "noon_elevation_deg"):
        assert key in d
    rise = datetime.fromisoformat(d["sunrise"].replace("Z", "+00:00"))
    assert (rise.hour, rise.minute) in ((2, 53), (2, 54))  # LIGHTING.md: about 02:54 UTC
    sets = datetime.fromisoformat(d["sunset"].replace("Z", "+00:00"))
    assert (sets.hour, sets.minute) in ((18, 57), (18, 58))
    assert d["t2"] == d["sunrise"] and d["t7"] == d["sunset"]
    assert d["t2"] < d["t4"] < d["t6"] < d["t7"]
    # noon elevation: 90 - 48.11 + 23.44 = 65.33 deg
    assert d["noon_elevation_deg"] == pytest.approx(65.33, abs=0.05)


def test_sun_polar_gives_nulls(capsys):
    rc, out, _ = _run(capsys, "sun", "--lat", "78.25", "--lon", "15.47", "--date",
                      "2024-06-21", "--tz", "Arctic/Longyearbyen", "--json")  # fmt: skip
    assert rc == 0
    d = json.loads(out)
    assert d["sunrise"] is None and d["sunset"] is None and d["t2"] is None
    assert d["polar"] == "day" and d["t_local_s"] == [0.0, 0.0, 86400.0, 86400.0]
    rc, out, _ = _run(capsys, "sun", "--lat", "78.25", "--lon", "15.47", "--date",
                      "2024-12-21", "--json")  # fmt: skip
    assert json.loads(out)["polar"] == "night"


def test_sun_paper_and_explicit_modes(capsys):
    rc, out, _ = _run(capsys, "sun", "--lat", "48.1103", "--lon", "16.5697", "--date",
                      "2024-01-15", "--keyframes", "paper", "--json")  # fmt: skip
    d = json.loads(out)
    assert d["keyframes"] == "paper" and d["t2"] == "2024-01-15T04:30:00Z"
    rc, out, _ = _run(capsys, "sun", "--lat", "48.1103", "--lon", "16.5697", "--date",
                      "2024-01-15", "--keyframes", "t2=06:00,t4=07:00,t6=17:00,t7=18:00",
                      "--json")  # fmt: skip
    assert json.loads(out)["t7"] == "2024-01-15T17:00:00Z"
    rc, out, _ = _run(capsys, "sun", "--lat", "48.1", "--lon", "16.6", "--date", "2024-01-15")
    assert rc == 0 and "sunrise" in out  # text form


@pytest.mark.parametrize(
    "argv",
    [
        ["sun", "--lat", "91", "--lon", "0", "--date", "2024-01-01"],
        ["sun", "--lat", "10", "--lon", "0", "--date", "2024-13-01"],
        ["sun", "--lat", "10", "--lon", "0"],
        ["sun", "--lat", "10", "--lon", "0", "--date", "2024-01-01", "--tz", "Mars/Olympus"],
        ["sun", "--lat", "10", "--lon", "0", "--date", "2024-01-01", "--keyframes", "t2"],
        ["sun", "--lat", "10", "--lon", "0", "--date", "2024-01-01", "--keyframes",
         "t2=06:00,t4=05:00,t6=17:00,t7=18:00"],
    ],
)  # fmt: skip
def test_sun_bad_arguments_exit_2_with_one_line(argv):
    p = subprocess.run([sys.executable, "-m", "simplugin", *argv], capture_output=True, text=True)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert p.stdout == ""


def test_default_time_zone_far_from_loww(capsys):
    from simplugin.commands.bake_ambient import default_tz

    assert default_tz(48.1, 16.6) == "Europe/Vienna"
    assert default_tz(-33.94, 151.18) == "Australia/Sydney"  # UTC+11 in December
    assert default_tz(40.64, -73.78) == "America/New_York"
    assert default_tz(51.47, -0.45) == "Europe/London"
    rc, out, _ = _run(capsys, "sun", "--lat", "-33.9399", "--lon", "151.1753",
                      "--date", "2024-12-21", "--json")  # fmt: skip
    d = json.loads(out)
    # Sydney, 21 December: sunrise about 05:41 AEDT = 18:41 UTC the day before
    assert d["tz"] == "Australia/Sydney" and d["sunrise"].startswith("2024-12-20T18:4")
