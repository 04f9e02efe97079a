"""The generated references (docs/mission-reference.md, docs/cli.md) match the code."""

from __future__ import annotations

import subprocess
import sys


def test_generated_docs_are_current(repo):
    res = subprocess.run(
        [sys.executable, str(repo / "scripts" / "gen_docs.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr + " — run: python scripts/gen_docs.py"


def test_mission_reference_lists_every_key(repo):
    from auvcover.config import describe
    from auvcover.mission.schema import SECTIONS

    text = (repo / "docs" / "mission-reference.md").read_text(encoding="utf-8")
    keys = [row[0] for name, cls in SECTIONS.items() for row in describe(cls, prefix=f"{name}.")]
    assert len(keys) > 50
    missing = [k for k in keys if f"`{k}`" not in text]
    assert missing == []
