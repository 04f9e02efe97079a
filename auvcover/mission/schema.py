"""The ``mission.yaml`` schema (``schema: auvcover/mission/1``): load, validate, dump.

A mission names the true world, embeds the plan (or a transect for vertical following) and
holds every section the simulator, perception and control read. Sections and their defaults
are the config dataclasses of the owning packages; this module only composes them.
Errors name the file and the YAML key path (``mission.yaml:control.horizontal.offset_m``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..config import field, from_mapping, to_mapping
from ..control.config import ControlConfig
from ..control.safety import SafetyConfig
from ..environment import CurrentConfig, WorldConfig
from ..errors import MissionError
from ..estimation.config import EstimationConfig
from ..mapping.config import MappingConfig
from ..planning.io import plan_from_mapping, plan_to_mapping
from ..planning.types import CoveragePlan
from ..sensors import AltimeterConfig, NavigationConfig, SonarConfig
from ..vehicle import VehicleConfig

__all__ = [
    "SCHEMA",
    "ExecutorConfig",
    "TransectConfig",
    "Mission",
    "load_mission",
    "mission_to_mapping",
    "dump_mission",
    "apply_overrides",
    "check_sonar_range",
    "sonar_range_needed",
    "SECTIONS",
]

SCHEMA = "auvcover/mission/1"


@dataclass(frozen=True)
class ExecutorConfig:
    """Task executor and simulation loop limits."""

    dt_s: float = field(0.1, doc="simulation and control step", gt=0.0, le=1.0)
    loop_timeout_s: float = field(
        3600.0, doc="a loop not closed after this long is abandoned", gt=0.0
    )
    mission_timeout_s: float = field(14400.0, doc="the mission is aborted after this long", gt=0.0)
    timeout_factor: float = field(
        3.0,
        doc="the loop and mission timeouts are at least this many times the planned duration (a loop's length × laps over the sway speed; the whole plan's estimate × laps)",
        ge=1.0,
    )
    approach_timeout_s: float = field(
        600.0, doc="give up approaching a start point after this long", gt=0.0
    )
    closure_radius_m: float = field(
        2.0, doc="loop closes when the vehicle returns within this distance of the start", gt=0.0
    )
    closure_min_fraction: float = field(
        0.8,
        doc="…and has travelled at least this fraction of the planned loop length",
        gt=0.0,
        le=2.0,
    )
    waypoint_tolerance_m: float = field(
        0.5, doc="a transit waypoint is reached within this distance", gt=0.0
    )
    laps: int = field(1, doc="laps per closed loop", ge=1)
    approach_speed_mps: float = field(
        0.2, doc="forward speed while approaching a start point with no profile in sight", gt=0.0
    )
    approach_engage_margin_m: float = field(
        1.0,
        doc="on the last transit leg, a front profile closer than δh plus this ends the transit",
        ge=0.0,
    )
    transit_face_distance_m: float = field(
        10.0,
        doc="on transit legs longer than this the vehicle faces its direction of travel",
        gt=0.0,
    )
    waypoint_slow_radius_m: float = field(
        2.0, doc="transit speed ramps down within this distance of a waypoint", gt=0.0
    )
    approach_depth_tolerance_m: float = field(
        0.5,
        doc="a front profile ends the transit early only once the depth is within this of the loop's depth (the map cells of the descent belong to other depths)",
        gt=0.0,
    )
    approach_wait_sweeps: float = field(
        1.0,
        doc="at the start of an approach the local map is cleared; the vehicle hovers for this many sonar sweeps (sector or ping periods) before creeping forward blind",
        ge=0.0,
    )
    surface_depth_m: float = field(0.3, doc="the vehicle has surfaced above this depth", gt=0.0)
    log_rate_hz: float = field(
        5.0, doc="rate of the telemetry channels (poses, errors, state)", gt=0.0
    )
    map_cloud_period_s: float = field(
        1.0, doc="time between occupied-cell point clouds in the log", gt=0.0
    )


@dataclass(frozen=True)
class TransectConfig:
    """A vertical-profile transect (mission ``type: transect``), as in the paper's C-object run."""

    start_ne_m: tuple[float, float] = field((0.0, 0.0), doc="start point, north and east")
    start_depth_m: float = field(2.0, doc="depth at which the transect starts", ge=0.0)
    heading_deg: float = field(0.0, doc="heading of the transect (0 = north)")
    length_m: float = field(
        50.0,
        doc="the transect ends when the vehicle has advanced this far along the heading from the start point (horizontal, projected on the heading; not the path length)",
        gt=0.0,
    )


SECTIONS: dict[str, type] = {
    "world": WorldConfig,
    "vehicle": VehicleConfig,
    "current": CurrentConfig,
    "navigation": NavigationConfig,
    "sonar": SonarConfig,
    "altimeter": AltimeterConfig,
    "mapping": MappingConfig,
    "estimation": EstimationConfig,
    "control": ControlConfig,
    "safety": SafetyConfig,
    "executor": ExecutorConfig,
    "transect": TransectConfig,
}


@dataclass(frozen=True, eq=False)
class Mission:
    """A validated mission. ``base_dir`` resolves relative paths in the file."""

    name: str = "mission"
    type: str = "coverage"
    seed: int = 0
    origin: np.ndarray = None  # type: ignore[assignment]  # (3,) easting, northing, elevation [m]
    crs: str | None = None
    plan: CoveragePlan | None = None
    world: WorldConfig = WorldConfig()
    vehicle: VehicleConfig = VehicleConfig()
    current: CurrentConfig = CurrentConfig()
    navigation: NavigationConfig = NavigationConfig()
    sonar: SonarConfig = SonarConfig()
    altimeter: AltimeterConfig = AltimeterConfig()
    mapping: MappingConfig = MappingConfig()
    estimation: EstimationConfig = EstimationConfig()
    control: ControlConfig = ControlConfig()
    safety: SafetyConfig = SafetyConfig()
    executor: ExecutorConfig = ExecutorConfig()
    transect: TransectConfig = TransectConfig()
    base_dir: Path = Path(".")

    @property
    def offset_key(self) -> str:
        """Where the offset δ followed comes from: the plan's Ω for a coverage mission (the
        horizontal follower keeps it), ``control.vertical.offset_m`` for a transect."""
        if self.type == "transect":
            return "control.vertical.offset_m"
        return "plan.params.offset_m" if self.plan is not None else "control.horizontal.offset_m"

    @property
    def offset_m(self) -> float:
        """The offset δ followed [m] (see :attr:`offset_key`)."""
        if self.type == "transect":
            return self.control.vertical.offset_m
        if self.plan is not None:
            return self.plan.params.offset_m
        return self.control.horizontal.offset_m

    def world_path(self) -> str:
        """World source resolved against the mission file's folder (``builtin:`` kept)."""
        src = self.world.source
        if src.startswith("builtin:") or os.path.isabs(src):
            return src
        return str((self.base_dir / src).resolve())


def _check_seed(seed: Any, where: str) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise MissionError(f"expected a non-negative integer, got {seed!r}", where=where)
    return seed


def mission_from_mapping(data: Any, *, where: str, base_dir: Path) -> Mission:
    if not isinstance(data, dict):
        raise MissionError("expected a YAML mapping at the top level", where=where)
    allowed = {"schema", "name", "type", "seed", "origin", "crs", "plan", *SECTIONS}
    for key in data:
        if key not in allowed:
            raise MissionError(
                f"unknown key; expected one of {', '.join(sorted(allowed))}", where=f"{where}:{key}"
            )
    schema = data.get("schema")
    if schema != SCHEMA:
        raise MissionError(f"expected schema: {SCHEMA}, got {schema!r}", where=f"{where}:schema")
    mtype = data.get("type", "coverage")
    if mtype not in ("coverage", "transect"):
        raise MissionError(f"expected coverage or transect, got {mtype!r}", where=f"{where}:type")
    seed = _check_seed(data.get("seed", 0), f"{where}:seed")
    origin = data.get("origin", [0.0, 0.0, 0.0])
    try:
        origin_arr = np.asarray(origin, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise MissionError(
            "expected [easting, northing, elevation] in metres", where=f"{where}:origin"
        ) from None
    sections = {}
    for key, cls in SECTIONS.items():
        try:
            sections[key] = from_mapping(cls, data.get(key), key)
        except MissionError as exc:
            exc.where = f"{where}:{exc.where}" if exc.where else where
            raise MissionError(exc.message, where=exc.where, hint=exc.hint) from None
    plan = None
    if mtype == "coverage":
        if "plan" not in data:
            raise MissionError(
                "a coverage mission needs a plan (run `auvcover plan`)", where=f"{where}:plan"
            )
        try:
            plan = plan_from_mapping(data["plan"], "plan")
        except MissionError as exc:
            raise MissionError(exc.message, where=f"{where}:{exc.where}") from None
        if not plan.loops:
            raise MissionError("the plan has no loops", where=f"{where}:plan.loops")
    m = Mission(
        name=str(data.get("name", "mission")),
        type=mtype,
        seed=seed,
        origin=origin_arr,
        crs=data.get("crs"),
        plan=plan,
        base_dir=base_dir,
        **sections,
    )
    check_sonar_range(m, f"{where}:sonar.max_range_m")
    return m


def sonar_range_needed(offset_m: float, vehicle: VehicleConfig) -> float:
    """Sonar range that lets the regions see a profile followed at ``offset_m`` with room to
    spare: 1.5 offsets plus the hull length [m]."""
    return 1.5 * offset_m + vehicle.length_m


def check_sonar_range(m: Mission, where: str) -> None:
    """The followed offset must lie well inside the sonar's range (at the end of the range
    the profile is seen by a few returns, if at all, and the approach never engages).
    ``where`` names the value (a file's key path or a flag)."""
    offset, key = m.offset_m, m.offset_key
    need = sonar_range_needed(offset, m.vehicle)
    if m.sonar.max_range_m < need:
        raise MissionError(
            f"{m.sonar.max_range_m:g} m is too short to follow at {key} = {offset:g} m: it needs "
            f"at least 1.5 offsets plus the hull length, {need:g} m",
            where=where,
            hint=f"raise it (e.g. --set sonar.max_range_m={need:g}) or lower the offset",
        )


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read and validate a mission file."""
    p = Path(path)
    if p.is_dir():
        raise MissionError("is a folder, expected a mission file (mission.yaml)", where=str(p))
    if not p.is_file():
        raise MissionError("mission file not found", where=str(p), hint="check the path")
    try:
        text = p.read_text()
    except OSError as exc:
        raise MissionError(f"cannot read: {exc.strerror}", where=str(p)) from None
    try:
        # libyaml's loader is ~6× faster on plans with long polylines
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 - a safe loader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{p}:{mark.line + 1}" if mark is not None else str(p)
        raise MissionError(f"invalid YAML: {getattr(exc, 'problem', exc)}", where=where) from None
    if data is None:
        raise MissionError("the file is empty", where=str(p))
    return mission_from_mapping(data, where=str(p), base_dir=p.resolve().parent)


def mission_to_mapping(m: Mission) -> dict[str, Any]:
    """Plain data for ``mission.yaml`` (schema first, plan last for readability)."""
    out: dict[str, Any] = {"schema": SCHEMA, "name": m.name, "type": m.type, "seed": m.seed}
    origin = np.zeros(3) if m.origin is None else m.origin
    out["origin"] = [round(float(v), 3) for v in origin]
    out["crs"] = m.crs
    for key in SECTIONS:
        if key == "transect" and m.type != "transect":
            continue
        out[key] = to_mapping(getattr(m, key))
    if m.plan is not None:
        out["plan"] = plan_to_mapping(m.plan)
    return out


_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Dumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):  # type: ignore[misc]
    pass


def _repr_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    # short numeric rows ([n, e] points) in flow style keep the file readable
    flow = len(data) <= 4 and all(isinstance(v, (int, float)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _repr_list)


def dump_mission(m: Mission, comments: Mapping[str, str] | None = None) -> str:
    """The YAML text of ``m``.

    ``comments`` maps dotted key paths (``navigation.gps_max_depth_m``) to a reason written
    as an end-of-line YAML comment on that key's line (see :func:`apply_overrides`).
    """
    text = yaml.dump(mission_to_mapping(m), Dumper=_Dumper, sort_keys=False, width=120)
    return _add_comments(text, comments) if comments else text


_KEY_LINE = re.compile(r"^( *)([A-Za-z_][A-Za-z0-9_]*):(.*)$")


def _add_comments(text: str, comments: Mapping[str, str]) -> str:
    """Append ``# reason`` to the lines of the block-style keys named in ``comments``."""
    out, stack = [], []  # stack: (indent, key) of the enclosing mappings
    for line in text.split("\n"):
        mt = _KEY_LINE.match(line)
        if mt:
            indent, key = len(mt.group(1)), mt.group(2)
            while stack and stack[-1][0] >= indent:
                stack.pop()
            path = ".".join([k for _, k in stack] + [key])
            stack.append((indent, key))
            reason = comments.get(path)
            if reason:
                line = f"{line}  # {reason}"
        out.append(line)
    return "\n".join(out)


def _override_error(exc: MissionError, where: str) -> MissionError:
    return MissionError(
        exc.message, where=f"{where} {exc.where}" if exc.where else where, hint=exc.hint
    )


def apply_overrides(
    m: Mission, overrides: Sequence[str], *, where: str = "--set", check_range: bool = True
) -> tuple[Mission, dict[str, str]]:
    """Apply ``KEY=VALUE`` overrides (``sonar.step_deg=0.9``) to a mission's sections.

    KEY is a dotted key path into a section (``control.horizontal.offset_m``) or ``name`` /
    ``seed``; VALUE is read as YAML (numbers, ``true``, ``null``, ``[1, 2]``). A trailing
    ``# reason`` is returned, to be written as a comment on that key by
    :func:`dump_mission`. Every value is validated like the mission file; errors name
    ``where`` and the key path. ``check_range=False`` skips the check of the sonar range
    against the offset (for checking values before the mission they go into exists). The
    ``plan`` is computed, not overridden: use the planning options.

    Returns
    -------
    (Mission, dict of key path → reason)
    """
    comments: dict[str, str] = {}
    sections: dict[str, Any] = {}
    top: dict[str, Any] = {}
    for item in overrides:
        # a comment starts at " #", as in YAML: "name=site#3" keeps its "#"
        mt = re.search(r"\s#", item)
        text, reason = (item[: mt.start()], item[mt.end() :]) if mt else (item, "")
        key, eq, raw = text.strip().partition("=")
        key = key.strip()
        if not eq or not key:
            raise MissionError(
                f"expected KEY=VALUE, got {item!r}", where=where, hint="e.g. sonar.step_deg=0.9"
            )
        try:
            value = yaml.safe_load(raw.strip()) if raw.strip() else None
        except yaml.YAMLError:
            raise MissionError(
                f"cannot read the value {raw.strip()!r}", where=f"{where} {key}"
            ) from None
        head, *rest = key.split(".")
        if head in ("name", "seed") and not rest:
            top[head] = value
        elif head in SECTIONS and rest and not (head == "transect" and m.type != "transect"):
            data = sections.setdefault(head, to_mapping(getattr(m, head)))
            node = data
            for i, part in enumerate(rest):
                if not isinstance(node, dict) or part not in node:
                    sub = ".".join([head, *rest[:i]])
                    known = ", ".join(sorted(node)) if isinstance(node, dict) else "none"
                    raise MissionError(f"unknown key; {sub} has {known}", where=f"{where} {key}")
                if i == len(rest) - 1:
                    node[part] = value
                else:
                    node = node[part]
        else:
            names = [s for s in SECTIONS if s != "transect" or m.type == "transect"]
            raise MissionError(
                f"unknown key; expected name, seed or a key of {', '.join(names)}",
                where=f"{where} {key}",
                hint="the plan comes from the planning options" if head == "plan" else None,
            )
        if reason.strip():
            comments[key] = reason.strip()
    changes: dict[str, Any] = {}
    try:
        for head, data in sections.items():
            changes[head] = from_mapping(SECTIONS[head], data, head)
    except MissionError as exc:
        raise _override_error(exc, where) from None
    if "name" in top:
        if not isinstance(top["name"], str) or not top["name"]:
            raise MissionError(f"expected a name, got {top['name']!r}", where=f"{where} name")
        changes["name"] = top["name"]
    if "seed" in top:
        changes["seed"] = _check_seed(top["seed"], f"{where} seed")
    out = replace(m, **changes)
    if sections and check_range:
        check_sonar_range(out, f"{where} sonar.max_range_m")
    return out, comments


def with_sections(m: Mission, **kwargs: Any) -> Mission:
    """A copy of ``m`` with some sections replaced."""
    return replace(m, **kwargs)
