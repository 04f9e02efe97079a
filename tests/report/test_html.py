"""report.html is self-contained, its images are PNGs, and headless Chromium loads and decodes
them (Debian's `chromium`; .ci/run installs it with `apt-get install -y chromium`)."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from auvcover.report import report, write_report
from auvcover.report.plots import FIGURES

#: the figures of a coverage mission's report (the side view is for transects)
COVERAGE_FIGURES = [name for name in FIGURES if name != "side_view"]

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None
)
_IMG = re.compile(r'<img alt="([a-z0-9_]+)" src="data:image/png;base64,([A-Za-z0-9+/=]+)">')


def _need_chromium() -> None:
    if CHROMIUM is None:
        msg = "chromium is not installed (apt-get install -y chromium)"
        if os.environ.get("AUVCOVER_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)


def _chromium(tmp_path, *args: str) -> list[str]:
    return [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",  # WebGL in software, for the 3D view
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--virtual-time-budget=20000",
        f"--user-data-dir={tmp_path / 'profile'}",
        *args,
    ]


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
    # nothing fetched from elsewhere: no external script, style or image; plotly.js inlined once
    assert not re.search(r"""<(script|img|link|iframe)[^>]+(src|href)=["']?(https?:|//)""", text)
    assert text.count("<script") == 2  # plotly.js, then the 3D view's drawing call
    assert text.count("Plotly.newPlot") >= 1
    assert (
        "true distance error (horizontal, at the vehicle&#x27;s depth) [m]: RMS / p95 / max" in text
    )
    for heading in (
        "Verdict: ",
        "Coverage by slope",
        "Mission parameters",
        "Interactive 3D view",
        "Events",
        "Loops",
    ):
        assert heading in text


def test_html_loads_in_headless_chromium(html_path, tmp_path):
    _need_chromium()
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
    dom = _dump_dom(tmp_path, probe)
    assert "<h1>auvcover report: synthetic-cylinder</h1>" in dom
    widths = [int(w) for w in re.findall(r'data-natural-width="(\d+)"', dom)]
    assert len(widths) == len(COVERAGE_FIGURES)
    assert min(widths) > 300  # decoded, not broken images (width 0)


def _dump_dom(tmp_path, page):
    """The DOM of ``page`` after headless Chromium has loaded it (and run its scripts)."""
    return subprocess.run(
        _chromium(tmp_path, "--dump-dom", page.as_uri()),
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    ).stdout


#: records uncaught errors, rejected promises and console.error calls from the page's start
_ERROR_PROBE = (
    "<script>window.__errors=[];"
    'window.addEventListener("error",e=>window.__errors.push(String(e.message)));'
    'window.addEventListener("unhandledrejection",e=>window.__errors.push(String(e.reason)));'
    "const __ce=console.error;console.error=(...a)=>{window.__errors.push(a.join(' '));__ce(...a)};"
    "</script>"
)


def test_3d_view_renders_without_console_errors(html_path, tmp_path):
    """The interactive view draws on a WebGL canvas (non-blank pixels in a screenshot of
    it) and the page logs no error."""
    from PIL import Image

    from auvcover.report.interactive import DIV_ID

    _need_chromium()
    text = html_path.read_text(encoding="utf-8")
    report_js = (
        '<script>window.addEventListener("load",()=>setTimeout(()=>{'
        f'const gd=document.getElementById("{DIV_ID}");'
        'document.body.setAttribute("data-errors",JSON.stringify(window.__errors));'
        'document.body.setAttribute("data-canvases",gd?gd.querySelectorAll("canvas").length:-1);'
        'document.body.setAttribute("data-traces",gd&&gd.data?gd.data.length:-1);'
        "},3000));</script></body>"
    )
    probe = tmp_path / "probe.html"
    probe.write_text(
        text.replace("<head>", "<head>" + _ERROR_PROBE, 1).replace("</body>", report_js),
        encoding="utf-8",
    )
    dom = _dump_dom(tmp_path, probe)
    assert re.search(r'data-errors="\[\]"', dom), re.findall(r'data-errors="([^"]*)"', dom)
    assert int(re.search(r'data-canvases="(-?\d+)"', dom).group(1)) >= 1
    # structure, imaged faces, planned path, navigation and true tracks
    assert int(re.search(r'data-traces="(-?\d+)"', dom).group(1)) >= 5
    # the view alone on a white page, screenshotted: the drawn structure and faces colour it
    shot = tmp_path / "view.png"
    alone = tmp_path / "alone.html"
    alone.write_text(
        text.replace(
            "</head>",
            f"<style>#{DIV_ID}{{position:fixed!important;left:0;top:0;width:900px!important;"
            "height:700px!important;z-index:99;background:#fff}</style></head>",
            1,
        ),
        encoding="utf-8",
    )
    subprocess.run(
        _chromium(tmp_path, f"--screenshot={shot}", "--window-size=900,700", alone.as_uri()),
        capture_output=True,
        timeout=180,
        check=True,
    )
    px = np.asarray(Image.open(shot).convert("RGB"))[100:650, 50:850].reshape(-1, 3)
    non_white = float(np.mean(px.min(axis=1) < 235))
    colours = len(np.unique(px // 8, axis=0))
    assert non_white > 0.05, non_white
    assert colours > 40, colours
