"""The FlightGear side of the link: the protocol file parses, the Nasal's string building
(re-implemented here from the FORMATS it holds) makes sentences the decoder accepts and
that match what the real FlightGear wrote, the command installs the files, and
docs/flightgear.md names the options the command prints.

FlightGear itself is not run: the Debian package's data is 1.3 GB to download (1.8 GB
installed) and fgfs needs an OpenGL display.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from bus_adapters.nmea import decode_sentence
from simplugin import flightgear
from simplugin.cli import main
from simplugin.commands.flightgear import fgfs_options

NAS = flightgear.data_file("addon/addon-main.nas").read_text()
DOC = Path(__file__).resolve().parents[1] / "docs" / "flightgear.md"
FG = Path(__file__).resolve().parents[2] / "shared/external/flightgear/fg2020_loww_link.nmea"


def test_protocol_and_addon_metadata_parse_and_agree_with_the_nasal():
    root = ET.parse(flightgear.data_file("simplugin.xml")).getroot()
    assert root.tag == "PropertyList"
    out = root.find("generic/output")
    assert out.findtext("line_separator") == "newline"
    nodes = [c.findtext("node") for c in out.findall("chunk")]
    assert nodes == ["/sim/simplugin/psimw", "/sim/simplugin/psimt", "/sim/simplugin/mda"]
    assert all(c.findtext("type") == "string" for c in out.findall("chunk"))
    # the Nasal writes exactly those properties
    assert re.findall(r'setprop\("(/sim/simplugin/\w+)"', NAS) == nodes
    meta = ET.parse(flightgear.data_file("addon/addon-metadata.xml")).getroot()
    assert meta.findtext("meta/file-type") == "FlightGear add-on metadata"
    assert meta.findtext("addon/identifier") == "org.simplugin.link"
    assert "var main = func(addon)" in NAS


# ---- the Nasal's string building, in Python -----------------------------------------

FORMATS = dict(re.findall(r'(\w+): "([^"]+)"', NAS[NAS.index("var FORMATS") :].split("};")[0]))
COVER = {"clear": 0.0, "few": 0.25, "scattered": 0.5, "broken": 0.75, "overcast": 1.0}


def xor8(a: int, b: int) -> int:  # the Nasal's arithmetic XOR, step for step
    r, p = 0, 1
    for _ in range(8):
        if a % 2 != b % 2:
            r += p
        a, b, p = a // 2, b // 2, p * 2
    return r


def nasal_sentence(body: str) -> str:
    c = 0
    for ch in body.encode("ascii"):
        c = xor8(c, ch)
    return f"${body}*{c:02X}"


def clamp01(x):
    return 0 if x < 0 else (1 if x > 1 else x)


def nasal_update(p: dict) -> list[str]:
    vis = p.get("/environment/visibility-m", 30000)
    cover = max([COVER.get(c, 0.0) for c in p.get("layers", [])] + [0.0])
    rain, snow = p.get("/environment/rain-norm", 0), p.get("/environment/snow-norm", 0)
    if snow > 0.05:
        cond = ("snow", clamp01(snow))
    elif rain > 0.05:
        cond = ("rain", clamp01(rain))
    elif vis < 1000:
        cond = ("fog", clamp01(1 - vis / 1000))
    elif cover >= 0.75:
        cond = ("overcast", 0.0)
    else:
        cond = ("clear", 0.0)
    frozen = p.get("/sim/freeze/clock", 0) or p.get("/sim/freeze/master", 0)
    rate = 0.0 if frozen else p.get("/sim/speed-up", 1.0)
    inhg = p.get("/environment/pressure-inhg", 29.92)
    kt = p.get("/environment/wind-speed-kt", 0)
    return [
        nasal_sentence(FORMATS["psimw"] % (cond[0], cond[1], vis, cover)),
        nasal_sentence(FORMATS["psimt"] % rate),
        nasal_sentence(
            FORMATS["mda"]
            % (
                inhg,
                inhg * 33.8639 / 1000.0,
                p.get("/environment/temperature-degc", 15),
                p.get("/environment/relative-humidity", 50),
                p.get("/environment/wind-from-heading-deg", 0),
                kt,
                kt * 1852.0 / 3600.0,
            )
        ),
    ]


def test_the_nasal_xor_is_xor():
    assert all(xor8(a, b) == a ^ b for a in range(128) for b in range(256))
    assert set(FORMATS) == {"psimw", "psimt", "mda"}


LOWW_FOG = {
    "/environment/visibility-m": 600.0,
    "layers": ["overcast", "few"],
    "/environment/pressure-inhg": 29.929,
    "/environment/temperature-degc": 9.2,
    "/environment/relative-humidity": 86.9,
    "/environment/wind-from-heading-deg": 270.0,
    "/environment/wind-speed-kt": 10.0,
}


def test_the_nasal_sentences_are_what_flightgear_wrote():
    psimw, psimt, mda = nasal_update(LOWW_FOG)
    assert psimw == "$PSIMW,fog,0.40,600,1.00*0D"
    assert psimt == "$PSIMT,1.000*50"
    assert mda == "$WIMDA,29.929,I,1.0135,B,9.2,C,,,86.9,,,,270.0,T,,M,10.0,N,5.1,M*29"


@pytest.mark.external
def test_the_same_bytes_are_in_the_capture_of_the_real_link():
    if not FG.is_file():
        pytest.skip(f"capture {FG} absent")
    text = FG.read_text()
    assert all(s in text for s in nasal_update(LOWW_FOG))
    assert nasal_update({**LOWW_FOG, "/sim/speed-up": 10.0})[1] in text
    assert nasal_update({**LOWW_FOG, "/sim/freeze/clock": 1})[1] in text


@pytest.mark.parametrize(
    "props",
    [
        {},
        LOWW_FOG,
        {"/environment/rain-norm": 0.7, "layers": ["broken"], "/environment/visibility-m": 4000},
        {"/environment/snow-norm": 1.4, "/environment/temperature-degc": -12.5},
        {"/sim/speed-up": 32.0, "/environment/wind-from-heading-deg": 359.9},
        {"/sim/freeze/master": 1, "/environment/visibility-m": 12.0},
    ],
)
def test_the_decoder_accepts_every_sentence_the_nasal_builds(props):
    for text in nasal_update(props):
        d = decode_sentence(text)  # checksum required
        assert d.reject is None and d.field_rejects == () and d.updates, text
    w = decode_sentence(nasal_update(props)[0]).updates[0]
    assert w.visibility_m == round(props.get("/environment/visibility-m", 30000))


# ---- the command ----------------------------------------------------------------------


def test_install_into_fg_root_and_print(tmp_path, capsys):
    root = tmp_path / "fgdata"
    (root / "Protocol").mkdir(parents=True)
    assert main(["flightgear-protocol", "--install", str(root)]) == 0
    out = capsys.readouterr().out
    assert (root / "Protocol" / "simplugin.xml").read_bytes() == flightgear.data_file(
        "simplugin.xml"
    ).read_bytes()
    assert (root / "simplugin-addon" / "addon-main.nas").is_file()
    assert f"--addon={root / 'simplugin-addon'}" in out
    assert main(["flightgear-protocol", "--install", str(root)]) == 0  # same files: fine
    (root / "Protocol" / "simplugin.xml").write_text("<PropertyList/>")
    assert main(["flightgear-protocol", "--install", str(root)]) == 1
    assert "differs" in capsys.readouterr().err
    assert main(["flightgear-protocol", "--install", str(root), "--force"]) == 0
    assert main(["flightgear-protocol", "--install", str(tmp_path / "nowhere")]) == 1
    capsys.readouterr()
    assert main(["flightgear-protocol", "--print", "addon/addon-main.nas"]) == 0
    assert capsys.readouterr().out == NAS
    assert main(["flightgear-protocol", "--print", "nope"]) == 2


def test_docs_name_the_options_the_command_prints():
    text = DOC.read_text()
    for option in fgfs_options("X", "/dev/ttyUSB0", 4800)[1:]:
        assert option in text, option
    assert "--addon=" in text and "simplugin flightgear-protocol --install" in text
    assert "serial:///dev/ttyUSB0" in text


# ---- the clock through the real FlightGear's time messages ----------------------------


def capture_clock(rate_source: str):
    """Feed the capture's RMC (and, for ``host``, its $PSIMT) to the clock, one message a
    second on a fake wall clock; returns (jump indexes, the clock error at each message)."""
    from datetime import datetime, timedelta, timezone

    from bus_adapters.nmea import NmeaDecoder
    from bus_adapters.updates import RateUpdate, TimeUpdate
    from simplugin.clock import SimClock

    dec = NmeaDecoder()
    clock = SimClock(datetime(2024, 1, 1, tzinfo=timezone.utc), rate_source=rate_source)
    i, jumps, errors = -1, [], []
    for line in FG.read_text().splitlines():
        if not line.startswith("$"):
            continue
        for u in dec.decode(line).updates:
            if isinstance(u, RateUpdate) and i >= 0:
                clock.apply(u, i + 0.3)
            if isinstance(u, TimeUpdate):
                i += 1
                if clock.apply(u, i + 0.3) == "jump":
                    jumps.append(i)
                host = datetime.combine(u.date, datetime.min.time(), timezone.utc)
                host += timedelta(seconds=u.seconds)
                errors.append((clock.now(i + 0.3).utc - host).total_seconds())
    return jumps, errors


@pytest.mark.external
def test_the_capture_clock_with_the_rate_estimated():
    """FlightGear's clock in the capture: +1 h and -2 h steps, 10x for 11 s, frozen 9 s,
    a time warp (~30 s per second, which its /sim/speed-up does not show) for 8 s."""
    if not FG.is_file():
        pytest.skip(f"capture {FG} absent")
    jumps, errors = capture_clock("estimate")
    # the lock, one per step, at most one at each start and end of 10x and of the warp;
    # none at the freeze
    assert jumps == [0, 252, 266, 280, 291, 323, 331]

    # the clock error (clock minus the message's whole second) once settled, per segment
    def worst(a, b):
        return max(abs(e) for e in errors[a:b])

    for a, b in ((3, 250), (255, 264), (269, 278), (294, 301), (314, 321), (334, len(errors))):
        assert worst(a, b) <= 1.0, (a, b)  # 1x: inside RMC's whole second
    assert worst(283, 290) <= 3.0  # 10x: 9-11 s between FlightGear's messages
    assert worst(302, 312) <= 2.0  # frozen: ahead by what ran on before the freeze showed
    assert worst(326, 330) <= 4.0  # the warp: 27-34 s between messages
    host_jumps, _ = capture_clock("host")  # $PSIMT said 1 during the warp
    assert len(host_jumps) > len(jumps)
