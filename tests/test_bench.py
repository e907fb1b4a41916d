"""The benchmark command runs end to end and reports every field (tiny sizes; the
figures themselves are measured by ``simplugin bench``, not asserted here)."""

from __future__ import annotations

import json
import re

from simplugin.cli import main


def _bench_script(name: str, *args: str, timeout: float = 180) -> str:
    """``bench/<name>`` run as a process with ``args``: its stdout (it must exit 0)."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "bench" / name
    run = subprocess.run(
        [sys.executable, str(script), *args], capture_output=True, text=True, timeout=timeout
    )
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_bench_json_has_every_field(tmp_path, capsys):
    out = tmp_path / "b.json"
    args = [
        "bench",
        "--scene",
        "test",
        "--sizes",
        "32x18",
        "--times",
        "12:00,22:30",
        "--weathers",
        "clear,fog",
        "--frames",
        "2",
        "--cameras",
        "tower_cab,overview",
        "-o",
        str(out),
    ]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "| tower_cab | 32x18 |" in table and "full/floor" in table
    assert "2 in flight ms" in table and "still view ms" in table
    r = json.loads(out.read_text())
    assert r["triangles_in_scene"] == r["floor_triangles"] > 0
    assert len(r["cases"]) == 2 * 2 * 2
    for c in r["cases"]:
        for key in (
            "median_ms",
            "p99_ms",
            "fps",
            "draw_calls",
            "triangles_submitted",
            "triangles_in_scene",
            "python_cpu_ms",
            "python_thread_ms",
            "floor_median_ms",
            "full_over_floor",
        ):
            assert key in c
        assert c["median_ms"] > 0 and c["draw_calls"] >= 2
        assert c["in_flight_2_ms"] > 0  # the frames back to back, two in flight
        # the static layer's frames were measured while it was copied
        assert c["still_view_ms"] is not None and c["still_view_ms"] > 0
        # CPU time of our own work fits in the wall time of the frame
        assert 0 < c["python_thread_ms"] < c["median_ms"]
        assert 0 < c["triangles_submitted"] <= c["triangles_in_scene"]


def test_bench_baseline_turns_every_optimisation_off(tmp_path):
    out = tmp_path / "b.json"
    assert (
        main(
            [
                "bench",
                "--scene",
                "test",
                "--sizes",
                "32x18",
                "--times",
                "12:00",
                "--weathers",
                "clear",
                "--frames",
                "1",
                "--cameras",
                "overview",
                "--baseline",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    r = json.loads(out.read_text())
    assert (r["cull"], r["lod"], r["front_to_back"], r["quality"]) == (False, False, False, "high")


def test_bench_bad_arguments_exit_2(capsys):
    assert main(["bench", "--scene", "test", "--sizes", "big"]) == 2
    assert main(["bench", "--scene", "test", "--cameras", "nope"]) == 2


def test_bench_passes_times_each_pass_and_counts_overdraw():
    out = _bench_script(
        "bench_passes.py", "--scene", "test", "--sizes", "32x18", "--frames", "2", "--overdraw",
        timeout=120,
    )  # fmt: skip
    for label in ("frame median", "static batch", "sky"):
        assert label in out, out
    m = re.search(r"([\d.]+) fragments shaded per covered pixel", out)
    assert m and float(m.group(1)) >= 1.0, out  # every covered pixel got at least one


def test_bench_layer_refresh_times_every_part_of_a_refresh():
    out = _bench_script("bench_layer_refresh.py", "--size", "160x90", "--rounds", "1")
    assert "16 parts a refresh" in out, out
    # every part of the refresh was drawn and timed, and the copied frames between
    for label in ["part  0", "part 15", "copied"]:
        assert re.search(rf"{label}\s+n=\s*\d+\s+median\s+[\d.]+ ms", out), (label, out)


def test_bench_relight_times_the_relight_whole_and_each_strip():
    out = _bench_script("bench_relight.py", "--size", "160x90", "--rounds", "1")
    assert "3 strips" in out, out
    for label in ["relight whole", "relight pass alone", "strip  0/3", "strip  2/3", "drawn whole"]:
        assert re.search(rf"{label}.*min\s+[\d.]+\s+median\s+[\d.]+ ms", out), (label, out)
    m = re.search(r"the scene covers (\d+) pixels", out)
    assert m and 0 < int(m.group(1)) < 160 * 90, out
    assert re.search(r"[\d.]+ ns a covered pixel", out), out


def test_bench_demo_stages_runs_the_demo_with_a_stage_left_out():
    out = _bench_script(
        "bench_demo_stages.py", "--rounds", "1", "--frames", "40", "--stages", "none,sky",
        "--", "--size", "320x180",
    )  # fmt: skip
    rows = [line.split() for line in out.splitlines()[1:]]
    assert [r[0] for r in rows] == ["none", "sky"]
    assert all(float(v) > 0 for r in rows for v in r[1:])  # p50, p95, p99, CPU a frame
