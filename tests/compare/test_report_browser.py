"""report.html in Debian's headless Chromium: no table or figure overflows the 1100 px column.

The page is copied with a small measuring script (the report itself has none) and loaded with
``--dump-dom``; the script writes every table's scroll width and its column's width into the
DOM. Without Chromium the test skips, saying why; with ``FUZZYDWA_REQUIRE_CHROMIUM=1`` (set by
``.ci/run``) that skip is a failure.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from fuzzydwa.compare.runner import compare

_MEASURE = """<script>window.addEventListener('load', () => {
  const col = document.body.clientWidth - parseFloat(getComputedStyle(document.body).paddingLeft)
      - parseFloat(getComputedStyle(document.body).paddingRight);
  const tables = [...document.querySelectorAll('table')].map(t => ({
      id: t.id, scroll: t.scrollWidth, box: t.getBoundingClientRect().width,
      parent: t.parentElement.clientWidth}));
  const body = document.body.getBoundingClientRect();
  const images = [...document.querySelectorAll('img')].map(i => ({
      alt: i.alt, right: i.getBoundingClientRect().right, loaded: i.naturalWidth > 0}));
  const out = {col, tables, images, bodyRight: body.right, bodyWidth: body.width,
               page: document.documentElement.scrollWidth};
  const pre = document.createElement('pre'); pre.id = 'measure';
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
});</script>"""


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    reason = "Chromium not found (install Debian's: apt-get install chromium)"
    if os.environ.get("FUZZYDWA_REQUIRE_CHROMIUM") == "1":
        pytest.fail(f"FUZZYDWA_REQUIRE_CHROMIUM=1 but {reason}")
    pytest.skip(reason)


def test_report_fits_its_column_in_chromium(tmp_path: Path, tiny_room) -> None:
    exe = _chromium()
    out = tmp_path / "out"
    compare(tiny_room("tiny-browser"), ["dwa", "fuzzy-dwa"], 2, out_dir=out, progress=False)
    page = tmp_path / "measured.html"
    page.write_text((out / "report.html").read_text(encoding="utf-8")
                    .replace("</body>", _MEASURE + "</body>"), encoding="utf-8")
    cmd = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", "--disable-dev-shm-usage", "--hide-scrollbars",
           f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1280,1400",
           "--virtual-time-budget=5000", "--dump-dom", page.resolve().as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    m = re.search(r'<pre id="measure">(.*?)</pre>', proc.stdout, re.S)
    assert m is not None, f"no measurement (rc {proc.returncode}): {proc.stderr[-2000:]}"
    r = json.loads(html.unescape(m.group(1)))
    assert r["col"] <= 1100 + 0.5
    assert r["page"] <= 1280  # no horizontal scrolling of the page
    ids = {t["id"] for t in r["tables"]}
    assert {"verdict-table", "summary-table", "runs-table"} <= ids
    for t in r["tables"]:
        # nothing wider than its column (the runs table was 1444 px in 1100)
        assert t["scroll"] <= t["parent"] + 1, t
        assert t["box"] <= r["col"] + 1, t
    assert len(r["images"]) >= 5
    for im in r["images"]:
        assert im["loaded"] and im["right"] <= r["bodyRight"] + 1, im
