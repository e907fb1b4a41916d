"""Parsing source URLs: ``scheme://target?key=value&...`` into a target and typed options."""

from __future__ import annotations

from typing import Any
from urllib.parse import parse_qsl


def convert(value: str) -> bool | int | float | str:
    """Query-string value -> bool, int, float or str."""
    low = value.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def split_url(
    url: str, scheme: str, known: frozenset[str] | set[str] | None = None
) -> tuple[str, dict[str, Any]]:
    """(target, options) of ``scheme://target[?query]``.

    With ``known``, the query after the *last* ``?`` is taken as options only when every key
    in it is known (so a pyserial URL's own query, ``spy://port?file=x``, stays in the
    target); without, the query after the first ``?`` always is.
    """
    prefix = f"{scheme}://"
    if not url.startswith(prefix):
        raise ValueError(f"not a {scheme}:// URL: {url!r}")
    rest = url[len(prefix) :]
    if known is None:
        target, _, query = rest.partition("?")
    else:
        target, sep, query = rest.rpartition("?")
        if not sep:
            target, query = rest, ""
        else:
            keys = {k for k, _ in parse_qsl(query, keep_blank_values=True)}
            unknown = {k for k in keys if k not in known and not k.startswith("id_")}
            if not keys or unknown:
                target, query = rest, ""
    options: dict[str, Any] = {}
    for key, value in parse_qsl(query, keep_blank_values=True, strict_parsing=False):
        options[key] = convert(value)
    return target, options


def pop_ids(options: dict[str, Any]) -> dict[str, int]:
    """Collect ``id_<role>=N`` options into ``{role: N}`` (removing them)."""
    ids = {}
    for key in [k for k in options if k.startswith("id_")]:
        value = options.pop(key)
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"{key} must be an integer identifier, not {value!r}")
        ids[key[3:]] = value
    return ids
