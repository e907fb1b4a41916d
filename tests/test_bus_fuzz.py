"""Property-based fuzzing of the decoders: nothing escapes, valid input is never lost."""

from __future__ import annotations

import math
import random
from datetime import date

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.nmea import NmeaFramer, decode_sentence, encode_zda, sentence
from bus_adapters.updates import (
    DateUpdate,
    Decoded,
    PositionUpdate,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    WeatherUpdate,
)

PROFILE = CanAerospaceProfile()
FAST = settings(max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def check_decoded(d: Decoded) -> None:
    assert isinstance(d, Decoded)
    outcomes = [bool(d.updates), d.reject is not None, d.ignored is not None]
    assert sum(outcomes) == 1, d
    for u in d.updates:
        assert isinstance(
            u, TimeUpdate | DateUpdate | RateUpdate | WeatherUpdate | PositionUpdate | StatusReport
        )
        if isinstance(u, TimeUpdate):
            assert math.isfinite(u.seconds) and 0 <= u.seconds < 86400
        if isinstance(u, RateUpdate):
            assert math.isfinite(u.rate) and u.rate >= 0
        if isinstance(u, WeatherUpdate):
            for value in u.carried().values():
                assert not isinstance(value, float) or math.isfinite(value)


# ---- CAN -----------------------------------------------------------------------------


_ROLE_TYPES = {PROFILE.id_of(r): PROFILE._by_role[r].data_type for r in PROFILE.roles}


@st.composite
def can_frames(draw):
    """Any frame at all, or (half the time) a known identifier with the right data type
    and service code 0, so the role decoders see random payloads (NaN and infinities
    included: 1 in 128 random float32 patterns)."""
    if draw(st.booleans()):
        frame_id = draw(st.integers(0, 0x1FFFFFFF))
        return frame_id, draw(st.binary(max_size=64)), draw(st.booleans())
    frame_id = draw(st.sampled_from(sorted(_ROLE_TYPES)))
    data = draw(st.binary(min_size=8, max_size=8))
    if draw(st.booleans()):
        data = data[:1] + bytes([_ROLE_TYPES[frame_id], 0]) + data[3:]
    return frame_id, data, False


@FAST
@given(can_frames())
def test_can_decoder_never_raises(frame):
    frame_id, data, extended = frame
    for accept in ("host", "ig"):
        d = PROFILE.decode(frame_id, data, is_extended_id=extended, accept=accept)
        check_decoded(d)
        if d.updates:
            assert d.sequence == data[3] and len(data) == 8


# ---- NMEA ----------------------------------------------------------------------------

TYPES = ["GPZDA", "GNRMC", "WIMDA", "WIMWV", "WIMWD", "IIXDR", "PSIMW", "PSIMT", "PSIMS", "GPGSV"]
FIELDS = st.text(alphabet="0123456789.-+,,,ACKMNPRTVWBEHISZ ", max_size=80)


@st.composite
def nmea_lines(draw):
    """Any bytes, any text, or a sentence of a known type with random fields and a valid
    checksum (so it reaches the sentence decoders)."""
    pick = draw(st.integers(0, 3))
    if pick == 0:
        return draw(st.binary(max_size=120)), False
    if pick == 1:
        return draw(st.text(max_size=100)), False
    return sentence(f"{draw(st.sampled_from(TYPES))},{draw(FIELDS)}"), True


@FAST
@given(nmea_lines())
def test_nmea_decoder_never_raises(case):
    line, checksummed = case
    for accept in ("host", "ig"):
        d = decode_sentence(line, accept=accept)
        check_decoded(d)
        if checksummed:
            assert d.reject not in ("bad_checksum", "no_checksum", "non_ascii")


@settings(max_examples=2_000, deadline=None)
@given(chunks=st.lists(st.binary(max_size=40), max_size=8), max_length=st.integers(11, 120))
def test_framer_never_raises_and_stays_bounded(chunks, max_length):
    framer = NmeaFramer(max_length)
    for chunk in chunks:
        for item in framer.feed(chunk):
            assert isinstance(item, str) or len(item) <= max_length
            if isinstance(item, bytes):
                check_decoded(decode_sentence(item))
        assert len(framer._buf) <= max_length


# ---- random bytes with valid sentences interleaved ----------------------------------


def valid_sentences(rng: random.Random, n: int) -> list[bytes]:
    out = []
    for i in range(n):
        if i % 3 == 0:
            out.append(sentence(f"PSIMT,{rng.randint(0, 720)}").encode())
        else:
            out.append(encode_zda(rng.uniform(0, 86399.99), date(2024, 1, 1 + i % 28)).encode())
    return out


def run_stream(valid: list[bytes], garbage: list[bytes], chunk_sizes: list[int]):
    stream = bytearray()
    for sent, junk in zip(valid, garbage, strict=True):
        stream += junk + sent + b"\r\n"
    framer, found, rejects = NmeaFramer(), [], 0
    pos, i = 0, 0
    while pos < len(stream):
        size = chunk_sizes[i % len(chunk_sizes)]
        i += 1
        for item in framer.feed(bytes(stream[pos : pos + size])):
            if isinstance(item, str):
                rejects += 1
                continue
            d = decode_sentence(item)
            if d.updates:
                found.append(item)
            else:
                rejects += 1
        pos += size
    return found, rejects


@settings(max_examples=500, deadline=None)
@given(
    garbage=st.lists(st.binary(max_size=200), min_size=1, max_size=30),
    chunk_sizes=st.lists(st.integers(1, 300), min_size=1, max_size=5),
    seed=st.integers(0, 2**32),
)
def test_random_bytes_with_valid_sentences_interleaved(garbage, chunk_sizes, seed):
    valid = valid_sentences(random.Random(seed), len(garbage))
    found, rejects = run_stream(valid, garbage, chunk_sizes)
    assert found == valid  # every valid one recovered, in order
    if any(g.strip(b"\r\n") for g in garbage):
        assert rejects >= 1  # and the rest counted, not silently taken


def test_one_megabyte_of_noise_with_a_thousand_sentences():
    rng = random.Random(1234)
    valid = valid_sentences(rng, 1000)
    garbage = [rng.randbytes(rng.randint(0, 2000)) for _ in valid]
    found, rejects = run_stream(valid, garbage, [1, 17, 4096, 333])
    assert found == valid
    assert rejects >= sum(1 for g in garbage if g.strip(b"\r\n")) // 2
