"""`quadbench paper --quick`: the files, the HTML tables, and a headless-Chromium render."""

import os
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("paper")
    proc = subprocess.run([sys.executable, "-m", "quadbench", "paper", "--quick", "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out


class _Tables(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables, self.imgs, self.rows = set(), 0, {}
        self._current = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self._current = a.get("id")
            self.tables.add(self._current)
        if tag == "tr" and self._current:
            self.rows[self._current] = self.rows.get(self._current, 0) + 1
        if tag == "img":
            assert a["src"].startswith("data:image/png;base64,")
            self.imgs += 1


def test_report_files_and_tables(report):
    for name in ("report.html", "metrics.csv", "metrics.json"):
        assert (report / name).stat().st_size > 0
    assert len(list((report / "figures").glob("*.png"))) >= 17
    p = _Tables()
    p.feed((report / "report.html").read_text())
    assert {"claims", "metrics", "breaking"} <= p.tables
    assert p.rows["claims"] >= 10 and p.rows["metrics"] >= 16
    assert p.imgs >= 17
    text = (report / "report.html").read_text()
    assert "cannot be rejected by a 0.2 kg vehicle" in text
    assert "not meaningful" in text


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    if os.environ.get("CI"):
        pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
    pytest.skip("chromium not installed here (apt-get install chromium); CI runs this test")


_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
          "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def test_report_renders_in_headless_chromium(report, tmp_path):
    exe = _chromium()
    url = (report / "report.html").as_uri()
    prof = str(tmp_path / "profile")
    dom = subprocess.run([exe, *_FLAGS, f"--user-data-dir={prof}", "--virtual-time-budget=10000",
                          "--dump-dom", url], capture_output=True, text=True, timeout=120).stdout
    marker = 'data-images-loaded="'
    assert marker in dom, dom[:500]
    loaded, total = dom.split(marker)[1].split('"')[0].split("/")
    assert int(total) >= 17 and loaded == total
    shot = tmp_path / "shot.png"
    subprocess.run([exe, *_FLAGS, f"--user-data-dir={prof}", "--window-size=1280,1600",
                    f"--screenshot={shot}", url], capture_output=True, timeout=120)
    import matplotlib.image

    img = matplotlib.image.imread(shot)[..., :3]
    non_white = np.mean(np.any(img < 0.9, axis=-1))
    assert non_white > 0.05 and img.std() > 0.05
