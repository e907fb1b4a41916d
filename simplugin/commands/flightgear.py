"""``simplugin flightgear-protocol``: print or install the FlightGear side of the link."""

from __future__ import annotations

import sys

from ..clioutput import add_json_flag, print_json


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "flightgear-protocol",
        help="print or install the FlightGear protocol file and Nasal add-on for the serial link",
        description="FlightGear's --nmea output carries the time (RMC) but no rate and no "
        "weather, and its generic protocol cannot compute NMEA checksums. simplugin ships a "
        "generic-protocol file (simplugin.xml, for $FG_ROOT/Protocol) and an add-on whose "
        "Nasal builds checksummed $PSIMW, $PSIMT and $WIMDA. Without options: list the "
        "files and the fgfs options; --print NAME prints one; --install FG_ROOT copies them.",
    )
    p.add_argument(
        "--print",
        dest="show",
        metavar="NAME",
        help="print a shipped file: simplugin.xml, addon/addon-main.nas, addon/addon-metadata.xml",
    )
    p.add_argument(
        "--install",
        metavar="FG_ROOT",
        help="copy simplugin.xml into FG_ROOT/Protocol/ (or into FG_ROOT if it is a Protocol "
        "folder) and the add-on into FG_ROOT/simplugin-addon/",
    )
    p.add_argument("--addon-dir", help="install the add-on folder here instead")
    p.add_argument("--force", action="store_true", help="replace files that differ")
    p.add_argument("--port", default="/dev/ttyUSB0", help="serial port in the printed options")
    p.add_argument("--baud", type=int, default=4800, help="baud rate in the printed options")
    add_json_flag(p, "the files (shipped or written) and the fgfs options")
    p.set_defaults(func=run)


def fgfs_options(addon: str, port: str, baud: int) -> list[str]:
    return [
        f"--addon={addon}",
        f"--nmea=serial,out,1,{port},{baud}",
        f"--generic=serial,out,1,{port},{baud},simplugin",
    ]


def run(args) -> int:
    from simplugin import flightgear

    shipped = flightgear.files()
    if args.show:
        path = shipped.get(args.show)
        if path is None:
            print(
                f"simplugin flightgear-protocol: error: no file {args.show!r}; "
                f"one of {', '.join(shipped)}",
                file=sys.stderr,
            )
            return 2
        sys.stdout.write(path.read_text())
        return 0
    if args.install:
        try:
            written = flightgear.install(args.install, args.addon_dir, force=args.force)
        except (FileNotFoundError, FileExistsError, PermissionError) as exc:
            print(f"simplugin flightgear-protocol: error: {exc}", file=sys.stderr)
            return 1
        addon = str(written[1].parent)
        if args.json:
            options = fgfs_options(addon, args.port, args.baud)
            print_json({"written": [str(p) for p in written], "fgfs": options})
            return 0
        for path in written:
            print(f"wrote {path}")
    else:
        addon = str(shipped["addon/addon-main.nas"].parent)
        if args.json:
            options = fgfs_options(addon, args.port, args.baud)
            print_json({"files": {k: str(v) for k, v in shipped.items()}, "fgfs": options})
            return 0
        for name, path in shipped.items():
            print(f"{name:26s} {path}")
    print("fgfs " + " ".join(fgfs_options(addon, args.port, args.baud)))
    return 0
