"""Read an auvcover MCAP log back as a :class:`~auvcover.recording.types.MissionLog`.

Only the channels the arrays need are decoded (telemetry ``/errors`` + ``/state`` + the two
pose channels, ``/estimation/*``, ``/events``, ``/meta``); the sonar beams, map clouds and
scene messages are skipped. A file that is missing, not an MCAP, not written by auvcover or
truncated raises :class:`~auvcover.errors.RecordingError`. ``recover=True`` reads a truncated
file (e.g. the ``.part`` left by a crash) record by record and keeps every complete chunk.
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap_protobuf.decoder import DecoderFactory

from ..errors import RecordingError
from ..planning.io import plan_from_mapping
from . import registry as reg
from .types import Event, MissionLog, RegionTrack

__all__ = ["read_log", "iter_log_messages", "MAGIC"]

MAGIC = b"\x89MCAP0\r\n"
_ERR_KEYS = ("offset_m", "d_m", "e_hf_m", "slope_rad", "true_d_m", "true_e_m", "clearance_m")


def _open_checked(path: Path) -> Any:
    if not path.is_file():
        raise RecordingError(
            "log file not found", where=str(path), hint="check the path given to -o"
        )
    f = open(path, "rb")  # noqa: SIM115 - caller closes
    head = f.read(len(MAGIC))
    f.seek(0)
    if head != MAGIC:
        f.close()
        raise RecordingError("not an MCAP file (bad magic bytes)", where=str(path))
    return f


def _stream_messages(
    f: Any, topics: set[str] | None
) -> Iterator[tuple[Schema | None, Channel, Message]]:
    """Record-by-record iteration that stops quietly at the first damaged record."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        for rec in StreamReader(f, skip_magic=False).records:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is not None and (topics is None or ch.topic in topics):
                    yield schemas.get(ch.schema_id), ch, rec
    except Exception:  # noqa: BLE001
        # a crash leaves a partial record at the end: everything before it was yielded
        return


_MESSAGE_OPCODE = 0x05
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, record length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def _chunk_messages(
    f: Any, summary: Any, topics: set[str] | None, where: Path
) -> Iterator[tuple[Schema | None, Channel, Message]] | None:
    """Messages of the wanted topics straight from the chunks the summary indexes, in file
    order; None when the file is not fully chunk-indexed (the caller uses mcap's reader).

    mcap's ``iter_messages`` parses every record of every chunk into objects and merges
    them in log-time order through a heap; here only the wanted channels' message records
    are sliced out of each decompressed chunk (CRC-checked when the writer stored one).
    On a one-hour seamount log this reads the report's channels 4× faster.
    """
    idx = list(summary.chunk_indexes or [])
    stats = summary.statistics
    if (
        not idx
        or stats is None
        or stats.message_count != sum(stats.channel_message_counts.values())
    ):
        return None
    channels = {
        cid: ch for cid, ch in summary.channels.items() if topics is None or ch.topic in topics
    }
    wanted = set(channels)
    if sum(stats.channel_message_counts.get(cid, 0) for cid in wanted) and not any(
        wanted & set(ci.message_index_offsets) for ci in idx
    ):
        return None  # chunks without message indexes: cannot tell where channels are

    def gen() -> Iterator[tuple[Schema | None, Channel, Message]]:
        for ci in sorted(idx, key=lambda c: c.chunk_start_offset):
            if not wanted & set(ci.message_index_offsets):
                continue
            f.seek(ci.chunk_start_offset)
            raw = f.read(ci.chunk_length)
            chunk = Chunk.read(ReadDataStream(io.BytesIO(raw[9:])))
            stream, size = get_chunk_data_stream(chunk)
            data = stream.read(size)
            if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
                raise RecordingError("damaged MCAP chunk (CRC mismatch)", where=str(where))
            pos, end = 0, len(data)
            while pos < end:
                op, length = _RECORD_HEAD.unpack_from(data, pos)
                body = pos + 9
                pos = body + length
                if op != _MESSAGE_OPCODE:
                    continue
                cid, seq, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, body)
                ch = channels.get(cid)
                if ch is None:
                    continue
                msg = Message(
                    channel_id=cid,
                    sequence=seq,
                    log_time=log_time,
                    publish_time=publish_time,
                    data=data[body + 22 : pos],
                )
                yield summary.schemas.get(ch.schema_id), ch, msg

    return gen()


def iter_log_messages(
    path: str | os.PathLike[str],
    topics: Iterable[str] | None = None,
    *,
    recover: bool = False,
    json_bytes: bool = False,
) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, decoded)`` for the given topics.

    JSON channels decode to dicts (or stay ``bytes`` with ``json_bytes``, for a caller that
    decodes many at once), protobuf channels to protobuf messages (decoded with the
    schema stored in the file). With ``recover``, a truncated file is read up to its last
    complete chunk instead of raising.
    """
    p = Path(path)
    want = None if topics is None else set(topics)
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    f = _open_checked(p)
    try:
        if recover:
            source: Iterable[tuple[Schema | None, Channel, Message]] = _stream_messages(f, want)
        else:
            reader = make_reader(f)
            try:
                summary = reader.get_summary()
            except Exception as exc:  # noqa: BLE001 - any damage means truncated
                raise RecordingError(
                    f"truncated or damaged MCAP ({type(exc).__name__})",
                    where=str(p),
                    hint="a crashed run leaves <log>.part; read it with read_log(path, recover=True)",
                ) from None
            if summary is None:
                raise RecordingError(
                    "truncated MCAP (no summary section)",
                    where=str(p),
                    hint="read it with read_log(path, recover=True) or `mcap recover`",
                )
            fast = _chunk_messages(f, summary, want, p)
            source = (
                fast
                if fast is not None
                else reader.iter_messages(topics=sorted(want) if want is not None else None)
            )
        for schema, channel, message in source:
            if channel.message_encoding == "json":
                data = message.data
                yield channel.topic, message.log_time, data if json_bytes else json.loads(data)
            else:
                dec = decoders.get(channel.id)
                if dec is None:
                    dec = factory.decoder_for(channel.message_encoding, schema)
                    decoders[channel.id] = dec
                yield channel.topic, message.log_time, dec(message.data) if dec else message.data
    except RecordingError:
        raise
    except McapError as exc:
        raise RecordingError(
            f"damaged MCAP: {exc}", where=str(p), hint="try recover=True"
        ) from None
    finally:
        f.close()


def _f(x: Any) -> float:
    return math.nan if x is None else float(x)


def read_log(path: str | os.PathLike[str], *, recover: bool = False) -> MissionLog:
    """Read a log into arrays (see :class:`MissionLog` for the fields and units).

    Raises :class:`RecordingError` for a missing, non-MCAP, non-auvcover or truncated file
    (unless ``recover``).
    """
    p = Path(path)
    meta: dict[str, Any] | None = None
    errors: dict[int, dict[str, Any]] = {}
    states: dict[int, dict[str, Any]] = {}
    truth: dict[int, tuple[float, float, float, float]] = {}
    nav: dict[int, tuple[float, float, float, float]] = {}
    events: list[Event] = []
    regions: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    topics_fixed = {reg.META, reg.ERRORS, reg.STATE, reg.TRUTH_POSE, reg.NAV_POSE, reg.EVENTS}

    def want(topic: str) -> bool:
        return topic in topics_fixed or topic.startswith("/estimation/")

    # topic filter: fixed topics plus every estimation channel present in the file
    topics = None if recover else _topics(p)
    if topics is not None:
        if reg.META not in topics:
            raise RecordingError("not an auvcover log (no /meta channel)", where=str(p))
        sel = [t for t in topics if want(t)]
    else:
        sel = None
    # the per-sample JSON channels are decoded in one json.loads per channel (3× faster)
    raw: dict[str, tuple[list[int], list[bytes]]] = {}
    for topic, ns, msg in iter_log_messages(p, sel, recover=recover, json_bytes=True):
        if sel is None and not want(topic):
            continue
        if isinstance(msg, (bytes, bytearray, memoryview)):
            if topic in (reg.ERRORS, reg.STATE) or topic.startswith("/estimation/"):
                stamps, datas = raw.setdefault(topic, ([], []))
                stamps.append(ns)
                datas.append(bytes(msg))
                continue
            msg = json.loads(msg)
        if topic == reg.ERRORS:
            errors[ns] = msg
        elif topic == reg.STATE:
            states[ns] = msg
        elif topic == reg.TRUTH_POSE or topic == reg.NAV_POSE:
            q = msg.pose.orientation
            pos = msg.pose.position
            row = (pos.x, pos.y, pos.z, 2.0 * math.atan2(q.z, q.w))
            (truth if topic == reg.TRUTH_POSE else nav)[ns] = row
        elif topic == reg.EVENTS:
            events.append(Event(t=ns * 1e-9, kind=msg["kind"], detail=msg.get("detail", {})))
        elif topic == reg.META:
            meta = msg
        else:
            regions.setdefault(topic[len("/estimation/") :], []).append((ns, msg))
    if meta is None or meta.get("format") != "auvcover/log/1":
        raise RecordingError("not an auvcover log (no auvcover /meta message)", where=str(p))
    for topic, (stamps, datas) in raw.items():
        msgs = json.loads(b"[" + b",".join(datas) + b"]")
        if topic == reg.ERRORS:
            errors.update(zip(stamps, msgs, strict=True))
        elif topic == reg.STATE:
            states.update(zip(stamps, msgs, strict=True))
        else:
            regions.setdefault(topic[len("/estimation/") :], []).extend(
                zip(stamps, msgs, strict=True)
            )
    times = sorted(errors)
    n = len(times)
    nanrow = (math.nan,) * 4
    t = np.array(times, dtype=np.int64) * 1e-9
    err = {k: np.array([_f(errors[ns].get(k)) for ns in times]) for k in _ERR_KEYS}
    st = [states.get(ns, {}) for ns in times]
    plan = None
    if meta.get("plan"):
        plan = plan_from_mapping(meta["plan"], "meta.plan")
    tracks = {}
    for name, rows in regions.items():
        rows.sort(key=lambda r: r[0])
        tracks[name] = RegionTrack(
            t=np.array([ns for ns, _ in rows], dtype=np.int64) * 1e-9,
            a=np.array([_f(m["a"]) for _, m in rows]),
            b=np.array([_f(m["b"]) for _, m in rows]),
            d=np.array([_f(m["d"]) for _, m in rows]),
            n=np.array([int(m["n"]) for _, m in rows], dtype=int),
            detected=np.array([bool(m["detected"]) for _, m in rows], dtype=bool),
        )
    return MissionLog(
        t=t,
        true_pose=np.array([truth.get(ns, nanrow) for ns in times], dtype=float).reshape(n, 4),
        est_pose=np.array([nav.get(ns, nanrow) for ns in times], dtype=float).reshape(n, 4),
        offset_m=err["offset_m"],
        distance_estimate_m=err["d_m"],
        distance_error_m=err["e_hf_m"],
        true_distance_m=err["true_d_m"],
        true_distance_error_m=err["true_e_m"],
        slope_rad=err["slope_rad"],
        clearance_m=err["clearance_m"],
        behaviour=np.array([s.get("behaviour", "") for s in st], dtype=object),
        state=np.array([s.get("state", "") for s in st], dtype=object),
        loop_index=np.array([int(s.get("loop", -1)) for s in st], dtype=int),
        events=sorted(events, key=lambda e: e.t),
        regions=tracks,
        meta=meta,
        plan=plan,
    )


def _topics(p: Path) -> list[str]:
    """Topics listed in the summary (raises RecordingError if there is none)."""
    f = _open_checked(p)
    try:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except Exception:  # noqa: BLE001 - any damage means truncated
            summary = None
        if summary is None:
            raise RecordingError(
                "truncated MCAP (no summary section)",
                where=str(p),
                hint="a crashed run leaves <log>.part; read it with read_log(path, recover=True)",
            )
        return sorted({ch.topic for ch in summary.channels.values()})
    finally:
        f.close()
