"""dem2d-analysis report (dem2d_analysis.report): one self-contained HTML
page per run. On a short run of configs/servo_box.ini: every picture is inline
PNG data that decodes, the summary on the page is the run's own
(summary.summarize), the configuration is the run's config.ini, nothing
outside the page is referenced, and the page appears whole (written under
a temporary name and renamed)."""
import base64
import html
import io
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

from PIL import Image

from dem2d_analysis import report, summary

SERVO = Path(__file__).resolve().parent.parent / "configs" / "servo_box.ini"


class Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.cells, self.pre, self.links, self._in_pre = [], [], "", [], False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a["src"])
        if tag in ("a", "link", "script") and (a.get("href") or a.get("src")):
            self.links.append(a.get("href") or a.get("src"))
        self._in_pre = tag == "pre"

    def handle_endtag(self, tag):
        if tag == "pre":
            self._in_pre = False

    def handle_data(self, data):
        if self._in_pre:
            self.pre += data
        else:
            self.cells.append(data)


def test_a_run_report_is_one_self_contained_page(run_dem2d, tmp_path):
    res = run_dem2d([SERVO, "-o", "run", "--force", "--quiet", "--set", "run.steps=300",
                     "--set", "output.snapshot_every=100", "--set", "output.log_every=10"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    run = tmp_path / "run"
    out = subprocess.run([sys.executable, "-m", "dem2d_analysis", "report", str(run), "-o", str(tmp_path / "r.html")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "r.html").read_text()
    p = Page()
    p.feed(text)
    assert len(p.imgs) == 2 and not p.links                  # energies and the last snapshot, nothing outside
    for src in p.imgs:
        assert src.startswith("data:image/png;base64,")
        im = Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1])))
        assert im.format == "PNG" and im.width > 300
    s = summary.summarize(run)
    cells = [c.strip() for c in p.cells if c.strip()]
    assert cells[cells.index("n_particles") + 1] == str(s["n_particles"])
    assert cells[cells.index("steps") + 1] == "300"
    assert p.pre == (run / "config.ini").read_text()
    assert "Not shown" not in text
    assert not list(tmp_path.glob("r.html.*.tmp"))
    # by default beside the run's files
    assert report.write(run) == str(run / "report.html") and (run / "report.html").read_text() == \
        report.build(run)
    assert html.escape("<") not in p.pre
