"""Runtime dependencies (issue 16, item 7): scipy, trimesh and matplotlib are extras; a
command that needs one says which extra in one line; the demo and render run without."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# a child interpreter where the extras cannot be imported (as after a plain `pip install .`)
BLOCK = (
    "import sys\n"
    "class _Block:\n"
    "    def find_spec(self, name, path=None, target=None):\n"
    "        if name.partition('.')[0] in ('scipy', 'trimesh', 'matplotlib', 'pynmea2'):\n"
    "            raise ImportError(f'blocked {name}')\n"
    "sys.meta_path.insert(0, _Block())\n"
    "from simplugin.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _without_extras(*argv, cwd=None):
    return subprocess.run(
        [sys.executable, "-c", BLOCK, *argv], capture_output=True, text=True, timeout=300, cwd=cwd
    )


def test_runtime_dependencies_exclude_the_extras():
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    runtime = {d.split(">")[0].split(";")[0].strip().lower() for d in meta["dependencies"]}
    assert not runtime & {"scipy", "trimesh", "matplotlib", "pynmea2"}
    extras = meta["optional-dependencies"]
    assert any(d.startswith("scipy") for d in extras["build"])
    assert any(d.startswith("trimesh") for d in extras["build"])
    assert any(d.startswith("matplotlib") for d in extras["plots"])
    assert any(d.startswith("pynmea2") for d in extras["test"])
    ci = (REPO / ".ci" / "run").read_text()
    assert "build" in ci and "plots" in ci  # the suite needs them


@pytest.mark.gl
def test_demo_and_render_run_without_the_extras(tmp_path):
    out = _without_extras(
        "demo", "--offscreen", "--scene", "test", "--frames", "5", "--size", "32x18",
        "--out", str(tmp_path / "d"),
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "d" / "report.json").is_file()
    assert not (tmp_path / "d" / "budget.png").exists()  # no matplotlib: no plot, no error
    out = _without_extras(
        "render", "--time", "12:00", "--size", "32x18", "--msaa", "0", "-o", str(tmp_path / "x.png")
    )
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize(
    "argv, extra",
    [
        (["build-airport", "-o", "a.glb"], "build"),
        (["run", "--scene", "test", "--offscreen", "--frames", "1", "--plot", "p.png"], "plots"),
        (
            ["bake-ambient", "--lat", "48", "--lon", "16", "--date", "2024-06-21", "-o", "a.png"],
            "plots",
        ),
    ],
)
def test_a_missing_extra_is_named_in_one_line(argv, extra, tmp_path):
    out = _without_extras(*argv, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and f"simplugin[{extra}]" in lines[0], out.stderr
    assert list(tmp_path.iterdir()) == []
