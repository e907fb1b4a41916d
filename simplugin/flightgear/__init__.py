"""FlightGear side of the serial link, shipped as package data.

* ``simplugin.xml``: a generic-protocol file for ``$FG_ROOT/Protocol/``; it sends the three
  sentences the addon builds.
* ``addon/`` (``addon-metadata.xml``, ``addon-main.nas``): a FlightGear add-on
  (``fgfs --addon=DIR``) whose Nasal builds checksummed ``$PSIMW``, ``$PSIMT`` and
  ``$WIMDA`` from FlightGear's properties once a (real) second.

FlightGear's own ``--nmea`` output carries the time (RMC); see docs/flightgear.md for the
``fgfs`` options.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

PROTOCOL = "simplugin.xml"
ADDON_DIR = "addon"
ADDON_FILES = ("addon-metadata.xml", "addon-main.nas")
ADDON_NAME = "simplugin-addon"


def data_file(name: str) -> Path:
    """Path of a shipped file (``simplugin.xml``, ``addon/addon-main.nas``...)."""
    return Path(str(resources.files(__name__).joinpath(name)))


def files() -> dict[str, Path]:
    """Shipped name -> path, the protocol first."""
    out = {PROTOCOL: data_file(PROTOCOL)}
    for name in ADDON_FILES:
        out[f"{ADDON_DIR}/{name}"] = data_file(f"{ADDON_DIR}/{name}")
    return out


def install(fg_root: str | Path, addon_dir: str | Path | None = None, force: bool = False):
    """Copy the protocol into ``fg_root/Protocol/`` (``fg_root`` may also name the
    ``Protocol`` folder itself) and the add-on into ``addon_dir/simplugin-addon/`` (default:
    next to the protocol, ``fg_root/simplugin-addon``). Returns the paths written.

    Raises ``FileNotFoundError`` when ``fg_root`` does not exist, ``FileExistsError`` when a
    different file is in the way and ``force`` is false.
    """
    root = Path(fg_root)
    if not root.is_dir():
        raise FileNotFoundError(f"no such folder: {root}")
    protocol_dir = root if root.name == "Protocol" else root / "Protocol"
    addon_root = Path(addon_dir) if addon_dir is not None else protocol_dir.parent
    plan = [(data_file(PROTOCOL), protocol_dir / PROTOCOL)]
    plan += [(data_file(f"{ADDON_DIR}/{n}"), addon_root / ADDON_NAME / n) for n in ADDON_FILES]
    for src, dst in plan:
        if dst.exists() and not force and dst.read_bytes() != src.read_bytes():
            raise FileExistsError(f"{dst} exists and differs (use --force to replace it)")
    from simplugin.outputs import write_bytes

    written = []
    for src, dst in plan:
        dst.parent.mkdir(parents=True, exist_ok=True)  # Protocol/ and the add-on's folder
        write_bytes(dst, src.read_bytes(), force=force, what="FlightGear file")
        written.append(dst)
    return written
