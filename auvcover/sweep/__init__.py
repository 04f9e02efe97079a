"""Monte-Carlo campaigns (``auvcover sweep``): worlds × plan options × ``--set`` grids ×
seeds, flown on Dask, one table row per run, a summary for gates and ``sweep.html``.

- :mod:`.spec`: parse and validate a campaign, expand it into runs;
- :mod:`.engine`: what a worker does (plan a world, fly a run, make its row);
- :mod:`.campaign`: the Dask cluster and the loop over finished runs;
- :mod:`.table`: the results table (Parquet and CSV, written as rows come in);
- :mod:`.summary`: the summary document (``summary.json``, ``--fail-if`` gates);
- :mod:`.html`: ``sweep.html``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .campaign import CampaignResult, run_campaign
from .spec import Campaign, RunSpec, build_campaign, parse_grid, parse_seeds, parse_world
from .summary import summarize

__all__ = [
    "Campaign",
    "CampaignResult",
    "RunSpec",
    "SweepOutputs",
    "build_campaign",
    "parse_grid",
    "parse_seeds",
    "parse_world",
    "run_campaign",
    "summarize",
    "write_outputs",
]


@dataclass(frozen=True)
class SweepOutputs:
    """The summary document and the files written next to the table."""

    summary: dict[str, Any]
    html_path: Path
    summary_path: Path


def write_outputs(campaign: Campaign, result: CampaignResult) -> SweepOutputs:
    """Summarize the campaign's rows and write ``summary.json`` and ``sweep.html``
    (atomically) into the campaign folder."""
    from ..fileio import atomic_write_text
    from .html import render_sweep_html

    rows = [r for r in result.rows if r["run_id"] in campaign.run_ids]
    doc = summarize(rows, campaign.param_keys)
    out = campaign.out_dir
    summary_path = atomic_write_text(out / "summary.json", json.dumps(doc, indent=2) + "\n", "-o")
    html_path = atomic_write_text(
        out / "sweep.html", render_sweep_html(doc, rows, f"auvcover sweep: {out.name}"), "-o"
    )
    return SweepOutputs(doc, html_path, summary_path)
