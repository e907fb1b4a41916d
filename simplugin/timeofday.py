"""Time of day: one home for seconds of day, "HH:MM[:SS]" text and simulation seconds."""

from __future__ import annotations

from datetime import datetime

_MOVER_EPOCH = datetime(2000, 1, 1)


def sim_seconds(utc: datetime) -> float:
    """Simulation time for the movers: seconds since 2000-01-01 UTC (their paths loop)."""
    return (utc - _MOVER_EPOCH.replace(tzinfo=utc.tzinfo)).total_seconds()
