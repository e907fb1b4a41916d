"""CAN sources: ``can://INTERFACE/CHANNEL[?opts]`` (any python-can interface) and
``slcan://SERIAL_URL_OR_DEVICE[@BAUD][?opts]`` (CAN over a serial adapter, Lawicel ASCII).

Options (query or keywords): ``dbc``, ``node_id``, ``host_node``, ``geoid_m``, ``id_<role>=N``
(see :class:`~bus_adapters.canaerospace.CanAerospaceProfile`), ``recv_timeout_s``, the
:class:`~bus_adapters.base.ThreadedSource` / :class:`~bus_adapters.base.TimeSource` ones;
anything else goes to ``can.Bus`` (``bitrate=500000``, ``receive_own_messages``...). Buses
are always built with ``ignore_config=True``; slcan with ``sleep_after_open=0``.

An slcan adapter's serial input is flushed on open (python-can's ``flush``: the tty's or
pty's kernel buffer). Everything that arrives after the open is live, however late the
reader gets to it; only a port whose flush clears nothing (``in_waiting`` no smaller after
it than before) still holds lines from before the open: exactly those bytes (to the end of
the line they end inside) are dropped and counted as ``stale_on_open`` (by line). A bus
object without a serial port that keeps frames through its flush: the frames it has at
once after the flush are the stale ones. ``flush_on_open=false`` keeps everything.
Nothing is judged by its content (a live host at 10x, or a late reader, spans host time).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import can
import serial

from .base import COMMON_OPTIONS, ThreadedSource
from .canaerospace import PROFILE_OPTIONS, CanAerospaceProfile, SequenceTracker
from .slcan_bus import SlcanLineError, open_slcan
from .updates import HostStatus
from .urls import pop_ids, split_url

log = logging.getLogger(__name__)

SOURCE_OPTIONS = COMMON_OPTIONS | {
    "recv_timeout_s",
    "bus_factory",
    "profile",
    "flush_on_open",
    *PROFILE_OPTIONS,
}
SLCAN_OPTIONS = frozenset({"bitrate", "rtscts", "listen_only", "poll_interval", "timeout"})
PORT_ERRORS = (can.CanError, OSError, serial.SerialException)


def parse_bus_url(url: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(python-can ``Bus`` keyword arguments, our options) for a ``can://`` or ``slcan://`` URL."""
    if url.startswith("can://"):
        target, options = split_url(url, "can")
        interface, _, channel = target.partition("/")
        if not interface:
            raise ValueError(f"no interface in {url!r}; expected can://INTERFACE/CHANNEL")
        bus_kwargs: dict[str, Any] = {"interface": interface, "channel": channel or None}
    elif url.startswith("slcan://"):
        target, options = split_url(url, "slcan", SOURCE_OPTIONS | SLCAN_OPTIONS)
        if not target:
            raise ValueError(f"no serial port in {url!r}")
        bus_kwargs = {
            "interface": "slcan",
            "channel": target,
            "sleep_after_open": 0,
        }
    else:
        raise ValueError(f"not a CAN URL: {url!r}")
    ours = {k: options.pop(k) for k in list(options) if k in SOURCE_OPTIONS}
    ids = pop_ids(options)
    if ids:
        ours["ids"] = ids
    bus_kwargs.update(options)
    return bus_kwargs, ours


def _waiting(port: Any) -> int:
    try:
        return int(getattr(port, "in_waiting", 0) or 0)
    except (TypeError, ValueError, OSError, serial.SerialException):
        return 0


def build_bus(bus_kwargs: dict[str, Any], factory: Any = None) -> can.BusABC:
    """``can.Bus(**bus_kwargs, ignore_config=True)`` (or ``factory(**...)``)."""
    kwargs = dict(bus_kwargs, ignore_config=True)
    if kwargs.get("interface") == "slcan":
        kwargs.setdefault("sleep_after_open", 0)
        if factory is None:  # python-can's slcan bus with a bounded line buffer
            return open_slcan(**kwargs)
    make: Any = factory or can.Bus  # python-can types Bus(channel, interface, ...) only
    bus: can.BusABC = make(**kwargs)
    return bus


def split_profile_options(options: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    profile = {
        k: options.pop(k) for k in list(options) if k in (*PROFILE_OPTIONS, "ids", "profile")
    }
    return profile, options


class CanSource(ThreadedSource):
    """CANaerospace over any python-can bus; see the module docstring."""

    _port_errors = PORT_ERRORS
    SETTINGS_OPTIONS = ("node_id", "dbc", "host_node", "ids")

    def __init__(self, url: str, **options: Any):
        bus_kwargs, ours = parse_bus_url(url)
        for key in list(options):
            if key in SOURCE_OPTIONS or key == "ids":
                ours[key] = options.pop(key)
        bus_kwargs.update(options)  # the rest: python-can arguments
        profile_opts, ours = split_profile_options(ours)
        profile = profile_opts.pop("profile", None)
        self.profile = profile or CanAerospaceProfile(**profile_opts)
        self._bus_kwargs = bus_kwargs
        self._factory = ours.pop("bus_factory", None)
        self._recv_timeout = float(ours.pop("recv_timeout_s", 0.05))
        self._flush_on_open = bool(ours.pop("flush_on_open", True))
        self._tracker = SequenceTracker()
        self._codes: dict[str, int] = {}
        super().__init__(url, **ours)
        self._start()

    def _open(self) -> Any:
        self._tracker.reset()
        bus = build_bus(self._bus_kwargs, self._factory)
        if self._flush_on_open and self._bus_kwargs.get("interface") == "slcan":
            self._flush_stale(bus)
        return bus

    def _flush_stale(self, bus: Any) -> None:
        """Flush ``bus``'s input; drop and count what the flush left from before the open."""
        port = getattr(bus, "serialPortOrig", None)  # python-can's slcan serial port
        before = _waiting(port)
        flush = getattr(bus, "flush", None)
        if flush is not None:
            flush()
        if port is not None:
            after = _waiting(port)
            if before and after >= before:
                old = port.read(before)
                while old and not old.endswith(b"\r") and len(old) < before + 64:
                    more = port.read(1)  # the rest of the line the stale bytes end inside
                    if not more:
                        break
                    old += more
                self._drop(max(1, old.count(b"\r")))
            return
        stale = 0
        while stale < 4096:
            try:
                if bus.recv(timeout=0) is None:
                    break
            except (SlcanLineError, ValueError, IndexError):  # a bad old line: stale all the same
                pass
            stale += 1
        if stale:
            self._drop(stale)

    def _drop(self, n: int) -> None:
        self._count_reject("stale_on_open", n)
        log.info("%s: dropped %d stale frames found on open", self.url, n)

    def _read(self, bus: Any) -> bool:
        try:
            msg = bus.recv(timeout=self._recv_timeout)
        except SlcanLineError as exc:  # too long or not ASCII: dropped, the port stays open
            self._count_reject(exc.reason)
            return True
        except (ValueError, IndexError):  # a malformed SLCAN line: python-can's parser raises
            self._count_reject("malformed_frame")
            return True
        if msg is None:
            return True
        self.handle_message(msg, received=None)
        return True

    def handle_message(self, msg: can.Message, received: float | None = None) -> None:
        """Decode one received frame and deliver it (also used by the replay source)."""
        stamp = time.perf_counter() if received is None else received
        if msg.is_error_frame:
            self._count_reject("error_frame")
            return
        if msg.is_remote_frame:
            self._count_reject("remote_frame")
            return
        decoded = self.profile.decode(
            msg.arbitration_id, bytes(msg.data), is_extended_id=msg.is_extended_id, accept="host"
        )
        self._deliver(decoded, stamp, self._tracker)

    def _write_status(self, bus: Any, status: HostStatus) -> None:
        for frame_id, data in self.profile.encode_status(status, self._codes):
            bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False), 0.1)

    def _close(self, bus: Any) -> None:
        bus.shutdown()
