"""Report releases of direct dependencies that pyproject.toml's upper bounds exclude.

A new major (or 0.x minor) release is not installed by anyone until a bound is raised on
purpose; this lists which bounds are now behind, so that raising them is a decision:

    python scripts/newer_than_bounds.py        # exit 0 always; one line per dependency behind

It asks the configured package index through ``pip index versions`` (the ordinary client),
so it sees what a user's ``pip install`` would see.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.version import InvalidVersion, Version

ROOT = Path(__file__).resolve().parents[1]


def direct_requirements() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    own = project["name"].lower()
    reqs = list(project.get("dependencies", []))
    for extra in project.get("optional-dependencies", {}).values():
        reqs.extend(extra)
    seen: dict[str, Requirement] = {}
    for text in reqs:
        r = Requirement(text)
        if r.name.lower() != own:  # an extra naming another extra of this project
            seen.setdefault(r.name.lower(), r)
    return list(seen.values())


def released_versions(name: str) -> list[Version]:
    out = subprocess.run(
        [sys.executable, "-m", "pip", "index", "versions", name],
        capture_output=True,
        text=True,
        check=False,
    ).stdout
    m = re.search(r"Available versions:\s*(.+)", out)
    versions = []
    for v in m.group(1).split(",") if m else []:
        try:
            versions.append(Version(v.strip()))
        except InvalidVersion:
            continue
    return [v for v in versions if not v.is_prerelease]


def main() -> int:
    behind = unknown = 0
    for req in direct_requirements():
        versions = released_versions(req.name)
        if not versions:
            unknown += 1
            print(f"  ?  {req.name}: the index lists no release (offline?)")
            continue
        newest = max(versions)
        allowed = [v for v in versions if req.specifier.contains(v)]
        if newest not in req.specifier and (not allowed or newest > max(allowed)):
            behind += 1
            best = max(allowed) if allowed else "none"
            print(
                f"  >  {req.name} {newest} is out; the bound '{req.specifier}' allows up to "
                f"{best}: try it with scripts/check_newest.sh after raising the bound"
            )
    if behind == 0 and unknown == 0:
        print("  every direct dependency's newest release is within its bounds")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
