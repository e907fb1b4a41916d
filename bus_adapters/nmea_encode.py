"""NMEA 0183 encoding: the sentences the host emulator sends and the status back channel."""

from __future__ import annotations

from datetime import date as Date

from .nmea_fields import KNOT, sentence
from .updates import HostStatus


def encode_zda(seconds: float, day: Date, talker: str = "GP") -> str:
    cs = int(round(seconds * 100.0))
    if cs >= 8640000:
        cs = 8639999
    h, rem = divmod(cs, 360000)
    m, rem = divmod(rem, 6000)
    s, c = divmod(rem, 100)
    return sentence(
        f"{talker}ZDA,{h:02d}{m:02d}{s:02d}.{c:02d},{day.day:02d},{day.month:02d},{day.year:04d},00,00"
    )


def encode_rate(rate: float) -> str:
    return sentence(f"PSIMT,{rate:.6g}")


def encode_weather(
    condition: str, intensity: float, visibility_m: float, cloud_cover: float
) -> str:
    return sentence(f"PSIMW,{condition},{intensity:.3f},{visibility_m:.0f},{cloud_cover:.3f}")


def encode_mda(
    temperature_c: float, pressure_hpa: float, wind_from_deg: float, wind_ms: float
) -> str:
    bar = pressure_hpa / 1000.0
    inhg = pressure_hpa / 33.8639
    kn = wind_ms / KNOT
    return sentence(
        f"WIMDA,{inhg:.3f},I,{bar:.4f},B,{temperature_c:.1f},C,,,,,,,"
        f"{wind_from_deg:.1f},T,,M,{kn:.1f},N,{wind_ms:.1f},M"
    )


def encode_status(status: HostStatus) -> str:
    body = (
        f"PSIMS,{status.frame % 2**32},{status.fps:.1f},{status.p99_ms:.2f},"
        f"{max(0, status.overruns_last_s)},{status.mode}"
    )
    if status.weather is not None:
        vis = "" if status.visibility_m is None else f"{status.visibility_m:.0f}"
        age = "" if status.weather_age_s is None else f"{min(status.weather_age_s, 1e6):.1f}"
        body += f",{status.weather},{vis},{status.weather_source or ''},{age}"
    return sentence(body)
