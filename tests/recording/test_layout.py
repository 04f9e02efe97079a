"""docs/foxglove-layout.json: every topic, field and frame it names is one the log writes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from auvcover.recording import Recorder, iter_log_messages
from auvcover.recording import registry as reg

LAYOUT = Path(__file__).resolve().parents[2] / "docs" / "foxglove-layout.json"


def _panels(node):
    if isinstance(node, str):
        yield node
    else:
        yield from _panels(node["first"])
        yield from _panels(node["second"])


def test_layout_names_what_the_log_writes(tmp_path):
    doc = json.loads(LAYOUT.read_text())
    ids = list(_panels(doc["layout"]))
    assert sorted(ids) == sorted(doc["configById"])
    kinds = {i.split("!")[0] for i in ids}
    assert {"3D", "Plot", "StateTransitions"} <= kinds

    three = doc["configById"]["3D!auvcover"]
    wanted = {
        reg.WORLD_MESH,
        reg.WORLD_PRIOR,
        reg.PLAN,
        reg.TRUTH_TRACK,
        reg.NAV_TRACK,
        reg.MAP,
        reg.SONAR,
    }
    assert wanted <= set(three["topics"]) <= set(reg.CHANNELS)
    assert all(three["topics"][t]["visible"] for t in wanted)

    # frames: the ones a log's /tf carries
    path = tmp_path / "l.mcap"
    with Recorder(path) as rec:
        rec.meta({"name": "t", "type": "coverage", "seed": 0, "dt_s": 0.1, "plan": None})
        eta = np.array([1.0, 2.0, 3.0, 0.1])
        rec.telemetry(0.1, eta, eta + 0.1, {}, {})
    frames = set()
    for _t, _ns, m in iter_log_messages(path, [reg.TF]):
        frames |= {m.parent_frame_id, m.child_frame_id}
    assert frames == {"map", "world", reg.FRAME_TRUE, reg.FRAME_NAV}
    assert three["followTf"] in frames
    assert {k.removeprefix("frame:") for k in three["transforms"]} <= frames

    # plotted fields: in the JSON schemas of their topics
    schemas = {reg.ERRORS: "auvcover.Errors", reg.STATE: "auvcover.State"}
    plotted = []
    for pid, cfg in doc["configById"].items():
        if pid.startswith(("Plot!", "StateTransitions!")):
            for p in cfg["paths"]:
                topic, field = p["value"].split(".", 1)
                assert field in reg.json_schema(schemas[topic])["properties"], p["value"]
                plotted.append(p["value"])
    assert {"/errors.true_e_m", "/errors.e_hf_m", "/state.behaviour"} <= set(plotted)
