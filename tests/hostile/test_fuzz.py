"""Property-based fuzzing (hypothesis) of every reader of user input: XYZ, ESRI ASCII and mesh
files, mission YAML, ``--set`` and MCAP logs. The property: the input is accepted, or it is
refused with an :class:`~auvcover.errors.AuvcoverError` (which the CLI prints as one line,
exit 2); never another exception. Inputs are small, so time and memory stay bounded; the
long profile (``HYPOTHESIS_PROFILE=long``) holds each example to 10 s.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import yaml
from hypothesis import given
from hypothesis import strategies as st

from auvcover.bathymetry import read_asc, read_mesh, read_xyz
from auvcover.errors import AuvcoverError
from auvcover.mission.schema import (
    Mission,
    apply_overrides,
    dump_mission,
    load_mission,
    mission_to_mapping,
)
from auvcover.recording import read_log, read_log_recovered

from .helpers import cli

NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(["-9999", "1e300", "1e15", "0", "-0.0", "nan", "1,5", ""]),
)
TOKEN = st.one_of(NUMBER, st.text(max_size=6), st.sampled_from(["#", ";", ",", "\t", "\x00"]))
LINE = st.lists(TOKEN, max_size=5).map(" ".join)
TEXT = st.lists(LINE, max_size=30).map("\n".join)


def _accepted_or_refused(call) -> None:
    try:
        call()
    except AuvcoverError as exc:
        assert "\n" not in str(exc).strip() or str(exc).count("\n") == 0


def _tmp(name: str, data: bytes) -> Path:
    d = Path(tempfile.mkdtemp(prefix="auvcover-fuzz-"))
    p = d / name
    p.write_bytes(data)
    return p


@given(TEXT, st.booleans())
def test_xyz_reader(text, z_is_depth):
    p = _tmp("f.xyz", text.encode("utf-8", "surrogatepass"))
    _accepted_or_refused(lambda: read_xyz(p, z_is_depth=z_is_depth))


def _grid(n: int, m: int) -> str:
    rows = [" ".join(str(-10 - (i + j) % 7) for j in range(m)) for i in range(n)]
    return f"ncols {m}\nnrows {n}\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n" + (
        "\n".join(rows)
    )


@given(
    st.integers(2, 5),
    st.integers(2, 5),
    st.lists(st.tuples(st.integers(0, 400), TOKEN), max_size=6),
)
def test_asc_reader(n, m, edits):
    text = _grid(n, m)
    for at, token in edits:  # overwrite a few places with other tokens
        at = at % (len(text) + 1)
        text = text[:at] + token + text[at + len(token) :]
    p = _tmp("g.asc", text.encode("utf-8", "surrogatepass"))
    _accepted_or_refused(lambda: read_asc(p))


OBJ = "v 0 0 -10\nv 10 0 -10\nv 0 10 -12\nv 10 10 -11\nf 1 2 3\nf 2 4 3\n"


@given(
    st.sampled_from(["m.stl", "m.obj", "m.ply", "m.off"]),
    st.one_of(
        st.binary(max_size=400),
        st.lists(st.tuples(st.integers(0, len(OBJ)), TOKEN), max_size=6).map(
            lambda edits: _edit(OBJ, edits).encode("utf-8", "surrogatepass")
        ),
    ),
)
def test_mesh_reader(name, data):
    p = _tmp(name, data)
    _accepted_or_refused(lambda: read_mesh(p))


def _edit(text: str, edits) -> str:
    for at, token in edits:
        at = at % (len(text) + 1)
        text = text[:at] + token + text[at:]
    return text


@given(st.data())
def test_mission_yaml(pool_dir, data):
    good = (pool_dir / "m.yaml").read_bytes()
    edits = data.draw(
        st.lists(st.tuples(st.integers(0, len(good) - 1), st.binary(max_size=4)), max_size=4)
    )
    out = bytearray(good)
    for at, chunk in edits:
        out[at : at + len(chunk)] = chunk
    p = pool_dir.parent / f"{pool_dir.name}-fuzz.yaml"
    p.write_bytes(bytes(out))
    _accepted_or_refused(lambda: load_mission(p))


YAML_VALUE = st.recursive(
    st.one_of(
        st.none(), st.booleans(), st.integers(-(10**12), 10**12), st.floats(), st.text(max_size=8)
    ),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=8,
)
KEYS = [
    "name",
    "seed",
    "origin",
    "crs",
    "world.source",
    "executor.laps",
    "executor.dt_s",
    "executor.log_rate_hz",
    "mapping.resolution_m",
    "sonar.rays_per_beam",
    "sonar.step_deg",
    "plan.params.offset_m",
    "plan.loops",
    "plan.dropped",
]


@given(st.sampled_from(KEYS), YAML_VALUE)
def test_mission_values(pool_dir, pool_mission, key, value):
    import copy

    data = copy.deepcopy(pool_mission)
    node = data
    *parents, last = key.split(".")
    for k in parents:
        node = node[k]
    node[last] = value
    p = pool_dir / "fuzz-values.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    _accepted_or_refused(lambda: load_mission(p))


SET_KEY = st.one_of(
    st.sampled_from(["name", "seed", "executor.laps", "sonar.step_deg", "world.source"]),
    st.text(max_size=12),
)
SET_VALUE = st.one_of(
    st.text(max_size=16),
    NUMBER,
    st.sampled_from(["[1, 2]", "{a: 1}", "!!binary aGk=", "&a [*a]", "*x"]),
)


@given(SET_KEY, SET_VALUE, st.one_of(st.just(""), st.text(max_size=12).map(lambda r: " # " + r)))
def test_set_overrides_round_trip(tmp_path_factory, key, value, reason):
    item = f"{key}={value}{reason}"
    try:
        m, comments = apply_overrides(Mission(), [item], check_range=False)
    except AuvcoverError:
        return
    path = tmp_path_factory.mktemp("set") / "m.yaml"
    path.write_text(dump_mission(m, comments))
    # the file loads back to exactly the values set, and nothing else was added
    assert yaml.safe_load(path.read_text()) == mission_to_mapping(m)


@given(
    st.lists(
        st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=3
    )
)
def test_log_reader(real_log, flips):
    data = bytearray(real_log.read_bytes())
    for at, mask in flips:
        data[int(at * len(data))] ^= mask
    p = _tmp("l.mcap", bytes(data))
    _accepted_or_refused(lambda: read_log(p))
    _accepted_or_refused(lambda: read_log_recovered(p))


@given(st.floats(0.01, 0.99))
def test_truncated_log_recovered_or_refused(real_log, frac):
    data = real_log.read_bytes()
    p = _tmp("l.mcap.part", data[: int(len(data) * frac)])
    _accepted_or_refused(lambda: read_log_recovered(p))


@given(TEXT)
def test_plan_cli_one_line(text):
    """The same XYZ fuzz through the command line: exit 0 or 2, one line on failure."""
    p = _tmp("c.xyz", text.encode("utf-8", "surrogatepass"))
    rc, err = cli(["plan", p, "-o", p.with_suffix(".yaml"), "-q"])
    assert rc in (0, 2), err
    if rc == 2:
        assert len(err.strip().splitlines()) == 1, err
