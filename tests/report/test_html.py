"""report.html is self-contained, its images are PNGs, and headless Chromium loads and decodes
them (Debian's `chromium`; .ci/run installs it with `apt-get install -y chromium`)."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess

import pytest

from auvcover.report import report, write_report
from auvcover.report.plots import FIGURES

#: the figures of a coverage mission's report (the side view is for transects)
COVERAGE_FIGURES = [name for name in FIGURES if name != "side_view"]

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None
)
_IMG = re.compile(r'<img alt="([a-z0-9_]+)" src="data:image/png;base64,([A-Za-z0-9+/=]+)">')


@pytest.fixture(scope="module")
def html_path(tmp_path_factory, circle, small_cylinder):
    out = tmp_path_factory.mktemp("html")
    write_report(report(circle, world_mesh=small_cylinder), out, "png")
    return out / "report.html"


def test_html_self_contained_with_png_images(html_path):
    text = html_path.read_text(encoding="utf-8")
    images = _IMG.findall(text)
    assert [name for name, _ in images] == COVERAGE_FIGURES
    for _, data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    # nothing fetched from elsewhere
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert "true distance error [m]: RMS / p95 / max" in text


def test_html_loads_in_headless_chromium(html_path, tmp_path):
    if CHROMIUM is None:
        msg = "chromium is not installed (apt-get install -y chromium)"
        if os.environ.get("AUVCOVER_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    # a copy of the page that records each image's decoded width once loaded
    probe = tmp_path / "probe.html"
    probe.write_text(
        html_path.read_text(encoding="utf-8").replace(
            "</body>",
            '<script>window.addEventListener("load",()=>{document.querySelectorAll("img")'
            '.forEach(i=>i.setAttribute("data-natural-width",i.naturalWidth))});</script></body>',
        ),
        encoding="utf-8",
    )
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--dump-dom",
        probe.as_uri(),
    ]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout
    assert "<h1>auvcover report: synthetic-cylinder</h1>" in dom
    widths = [int(w) for w in re.findall(r'data-natural-width="(\d+)"', dom)]
    assert len(widths) == len(COVERAGE_FIGURES)
    assert min(widths) > 300  # decoded, not broken images (width 0)
