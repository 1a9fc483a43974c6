"""``landsight report`` on a real (tiny) study run by the real runner, and the page in a
real headless browser (Debian's chromium over the DevTools protocol)."""

from __future__ import annotations

import base64
import hashlib
import json
import os
import select
import shutil
import socket
import struct
import subprocess
import time
import urllib.request
from html.parser import HTMLParser
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from landsight.core.exr import read_exr
from landsight.studies.cli import main

ROOT = Path(__file__).resolve().parents[2]
#: The tiny study (tests/conftest.py) as 4 samples: two suites x two sun elevations.
SWEEP = ('"suite" = [["camera", "lidar", "radar"], ["lidar", "radar"]]\n'
         '"sun.elevation_deg" = [15.0, 45.0]')


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, tiny_study) -> Path:
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study_inline

    tmp = tmp_path_factory.mktemp("report")
    f = tmp / "tiny.toml"
    f.write_text(tiny_study(name="tiny-report", sweep=SWEEP))
    out = tmp / "study"
    summary = run_study_inline(load_study(f), out, threads=2)
    assert summary.done == 4, summary.failures
    return out


@pytest.fixture(scope="module")
def report(study_dir) -> tuple[Path, str]:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["report", str(study_dir)])
    assert rc == 0
    return study_dir / "report.html", buf.getvalue()


def _records(study_dir: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(study_dir.glob("samples/*/record.json"))]


class _Imgs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.h3, self._in_h3 = [], [], False

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.srcs.append(dict(attrs).get("src", ""))
        self._in_h3 = tag == "h3"

    def handle_data(self, data):
        if self._in_h3:
            self.h3.append(data)

    def handle_endtag(self, tag):
        self._in_h3 = False


def _decode_png_uri(src: str) -> np.ndarray:
    prefix = "data:image/png;base64,"
    assert src.startswith(prefix), src[:40]
    raw = base64.b64decode(src[len(prefix):], validate=True)
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    img = cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_UNCHANGED)
    assert img is not None and img.shape[0] > 50 and img.shape[1] > 50
    return img


def _expected_images(study_dir: Path) -> int:
    """5 study figures + the paired comparison of the suites + 2 map panels (one per
    suite) + the 3-D view where GL renders."""
    has_3d = any((study_dir / "report").glob("view3d_*.png"))
    if not has_3d:  # then the page must say why instead
        assert '<div class="note">' in (study_dir / "report.html").read_text()
    return 8 + has_3d


EXPECTED_TITLES = ("Errors against ground truth vs Sun elevation (deg)",
                   "Shadow misclassification vs sun elevation",
                   "Selected site truly safe, per suite", "Site safety vs Sun elevation (deg)",
                   "Confusion matrices per sensor", "Paired comparison: suite")
#: Figures that draw rates or shares, each with its interval and n in the CSV.
RATE_FIGURES = ("errors_vs_sun_elevation_deg", "shadow_vs_sun_elevation", "site_safety",
                "site_safety_vs_sun_elevation_deg")


def test_report_files_and_last_line(report, study_dir):
    html_path, stdout = report
    assert stdout.strip().splitlines()[-1] == str(html_path.resolve())
    page = html_path.read_text()
    p = _Imgs()
    p.feed(page)
    for t in EXPECTED_TITLES:
        assert t in p.h3, (t, p.h3)
    assert sum(t.startswith("Maps of sample") for t in p.h3) == 2  # one per suite
    assert any(t.startswith("3-D view of") for t in p.h3)
    assert len(p.srcs) == _expected_images(study_dir)
    for src in p.srcs:
        _decode_png_uri(src)
    # self-contained: nothing loaded from elsewhere, no script
    assert "<script" not in page and "http://" not in page and "https://" not in page
    study = json.loads((study_dir / "study.json").read_text())
    assert study["config_hash"] in page and "camera+lidar+radar" in page
    # which truth, lander, rule sets and rule files scored the study, at the top
    assert page.index("<h2>What scored this study</h2>") < page.index("<h2>Figures</h2>")
    assert "<th>ground truth</th>" in page
    assert "contact: lander contact (footpads, resting plane, belly clearance)" in page
    digest = hashlib.sha256((ROOT / "hazard" / "rules" / "table1.toml").read_bytes()).hexdigest()
    assert f"lidar: table1 (hazard/rules/table1.toml, sha256 {digest[:16]})" in page
    assert "paper: " in page and "fusion/rules/camera.toml" in page
    assert "<th>rule-file digests</th><td>verified:" in page
    rep = study_dir / "report"
    for stem in (*RATE_FIGURES, "confusion"):
        assert (rep / f"{stem}.png").stat().st_size > 0
        assert len(pd.read_csv(rep / f"{stem}.csv")) > 0
    for stem in RATE_FIGURES:  # every plotted rate has its interval and n
        assert {"ci_low", "ci_high", "n"} <= set(pd.read_csv(rep / f"{stem}.csv").columns)
    # single frames with a swept x axis: no descent figures, no per-group error bars
    assert not list(rep.glob("descent_*")) and not list(rep.glob("error_rates_per_group*"))


def _truth_and_fused(sdir: Path):
    fused, _ = read_exr(sdir / "fused.exr")
    truth, _ = read_exr(sdir / "truth.exr")
    known = (fused["unknown"] < 0.5) & (truth.get("unknown", 0 * truth["safe"]) < 0.5)
    return fused, truth, known


def test_error_curve_numbers_match_the_maps(report, study_dir):
    """The plotted fused missed-hazard / false-alarm rates, recomputed from the EXR maps."""
    df = pd.read_csv(study_dir / "report" / "errors_vs_sun_elevation_deg.csv")
    for rec in _records(study_dir):
        fused, truth, known = _truth_and_fused(study_dir / "samples" / rec["sample_id"])
        safe = truth["safe"] > 0.5
        called_safe = fused["H"] >= 212.5  # SAFE class: above the RISKY/SAFE crossover
        n_unsafe = int((known & ~safe).sum())
        n_safe = int((known & safe).sum())
        sel = df[(df["sensor"] == "fused") & (df["sun.elevation_deg"]
                                                == rec["overrides"]["sun.elevation_deg"])
                 & (df["suite"] == "+".join(rec["overrides"]["suite"]))]
        missed = sel[sel["metric"] == "missed_hazard_rate"]["value"].item()
        alarm = sel[sel["metric"] == "false_alarm_rate"]["value"].item()
        # one sample per point: n = 1 and no interval
        assert (sel["n"] <= 1).all() and sel["ci_low"].isna().all()
        # a rate over no cells is NaN, never a number
        expected_missed = (known & ~safe & called_safe).sum() / n_unsafe if n_unsafe else None
        expected_alarm = (known & safe & ~called_safe).sum() / n_safe if n_safe else None
        for got, want in ((missed, expected_missed), (alarm, expected_alarm)):
            assert np.isnan(got) if want is None else got == pytest.approx(want)


def test_site_safety_and_confusion_numbers(report, study_dir):
    recs = _records(study_dir)
    site = pd.read_csv(study_dir / "report" / "site_safety.csv").set_index("group")
    for suite in ("camera+lidar+radar", "lidar+radar"):
        mine = [r for r in recs if "+".join(r["overrides"]["suite"]) == suite]
        k = sum(bool(r["metrics"]["site"]["truly_safe"]) for r in mine)
        assert site.loc[suite, "n_samples"] == len(mine) == 2
        assert site.loc[suite, "n_truly_safe"] == k
        # Wilson 95 % by its closed form (z = 1.96)
        z, n, p = 1.959963984540054, len(mine), k / len(mine)
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        assert site.loc[suite, "ci_low"] == pytest.approx(centre - half)
        assert site.loc[suite, "ci_high"] == pytest.approx(centre + half)
        assert site.loc[suite, "n"] == 2
    conf = pd.read_csv(study_dir / "report" / "confusion.csv")
    lidar_total = sum(int(np.sum(r["metrics"]["lidar"]["confusion"])) for r in recs)
    assert conf[conf["map"] == "lidar"]["count"].sum() == lidar_total
    cam = [r for r in recs if "camera" in r["metrics"]]
    assert conf[conf["map"] == "camera"]["count"].sum() == sum(
        int(np.sum(r["metrics"]["camera"]["confusion"])) for r in cam)
    assert set(conf["map"]) == {"camera", "lidar", "radar", "fused (camera+lidar+radar)",
                                "fused (lidar+radar)"}


class _Figures(HTMLParser):
    """Per ``<figure>`` of the page: its id and ``data-max-series``."""

    def __init__(self):
        super().__init__()
        self.series: dict[str, int] = {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure" and a.get("data-series"):
            self.series[a["id"]] = int(a["data-max-series"])


def test_no_axis_draws_more_than_four_series(report, study_dir, tmp_path):
    """Every drawn figure records the series of each of its axes; none has more than 4
    (the page carries the same numbers, which the browser test reads too)."""
    from landsight.studies.report.page import report_figures
    from landsight.studies.report.results import load_results

    items = report_figures(load_results(study_dir), tmp_path, max_panels=1, view3d=False)
    drawn = [it for it in items if it.png is not None]
    assert len(drawn) >= 6 and all(it.series_per_axis for it in drawn)
    assert max(it.max_series for it in drawn) <= 4
    # the error curves draw one series per sensor and fused: 4 (suite with the camera)
    errors = next(it for it in drawn if it.key == "errors_vs_sun_elevation_deg")
    assert errors.max_series == 4
    p = _Figures()
    p.feed(report[0].read_text())
    assert "errors_vs_sun_elevation_deg" in p.series and max(p.series.values()) <= 4


@pytest.mark.parametrize("case", ["missing", "not-study", "no-samples"])
def test_bad_input_is_one_line_exit_2(tmp_path, study_dir, capsys, case):
    d = tmp_path / "d"
    if case != "missing":
        d.mkdir()
    if case == "no-samples":
        shutil.copy(study_dir / "study.json", d / "study.json")
    assert main(["report", str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("landsight report: error: DIR:")
    assert {"missing": "does not exist", "not-study": "not a study folder",
            "no-samples": "no finished sample"}[case] in err[0]
    assert not (d / "report.html").exists()


# --- the page in a real browser ---------------------------------------------------------


class _DevTools:
    """A minimal Chrome DevTools Protocol client over a stdlib WebSocket (RFC 6455)."""

    def __init__(self, ws_url: str, timeout_s: float = 60.0) -> None:
        rest = ws_url.split("://", 1)[1]
        hostport, path = rest.split("/", 1)
        host, port = hostport.rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=timeout_s)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.sock.recv(1)
        assert b" 101 " in head.split(b"\r\n", 1)[0], head
        self.next_id = 0
        self.events: list[dict] = []

    def _recv_exact(self, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("DevTools socket closed")
            buf += chunk
        return buf

    def _recv(self) -> dict:
        data = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._recv_exact(8))[0]
            mask = self._recv_exact(4) if b1 & 0x80 else None
            payload = self._recv_exact(n)
            if mask:
                payload = bytes(c ^ mask[i % 4] for i, c in enumerate(payload))
            if b0 & 0x0F == 0x8:
                raise ConnectionError("DevTools socket closed by the browser")
            data += payload
            if b0 & 0x80:
                return json.loads(data)

    def send(self, method: str, **params) -> int:
        self.next_id += 1
        payload = json.dumps({"id": self.next_id, "method": method, "params": params}).encode()
        n = len(payload)
        head = bytes([0x81])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(head + mask + bytes(c ^ mask[i % 4] for i, c in enumerate(payload)))
        return self.next_id

    def call(self, method: str, **params) -> dict:
        want = self.send(method, **params)
        while True:
            msg = self._recv()
            if msg.get("id") == want:
                assert "error" not in msg, msg
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def wait_event(self, method: str, timeout_s: float = 60.0) -> dict:
        deadline = time.time() + timeout_s
        for e in self.events:
            if e["method"] == method:
                return e
        while time.time() < deadline:
            msg = self._recv()
            if "method" in msg:
                self.events.append(msg)
                if msg["method"] == method:
                    return msg
        raise TimeoutError(method)


@pytest.fixture(scope="module")
def chromium(tmp_path_factory):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("Debian's chromium is not installed (apt-get install -y chromium); "
                    "`make test` installs it where root and apt are available")
    profile = tmp_path_factory.mktemp("chromium-profile")
    proc = subprocess.Popen([exe, "--headless", "--disable-gpu", "--no-sandbox",
                             "--no-first-run", "--no-default-browser-check",
                             f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             "--window-size=1280,2400", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    port, deadline, buf = None, time.time() + 60, b""
    while port is None and time.time() < deadline and proc.poll() is None:
        ready, _, _ = select.select([proc.stderr], [], [], 1.0)
        if ready:
            buf += os.read(proc.stderr.fileno(), 4096)
            for line in buf.decode(errors="replace").splitlines():
                if "DevTools listening on ws://" in line:
                    port = int(line.split("ws://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1])
    if port is None:
        proc.kill()
        pytest.fail(f"chromium did not start its DevTools endpoint: {buf[-500:]!r}")
    yield port
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()


def _load_in_browser(port: int, path: Path) -> tuple[list, dict, str]:
    """Open ``path`` in a fresh tab; return (error events, page facts, screenshot base64)."""
    # a new tab per page (current Chromium wants PUT for /json/new)
    req = urllib.request.Request(f"http://127.0.0.1:{port}/json/new?about:blank", method="PUT")
    with urllib.request.urlopen(req, timeout=30) as r:
        target = json.loads(r.read())
    cdp = _DevTools(target["webSocketDebuggerUrl"])
    for domain in ("Runtime", "Log", "Page"):
        cdp.call(f"{domain}.enable")
    cdp.call("Page.navigate", url=path.resolve().as_uri())
    cdp.wait_event("Page.loadEventFired", timeout_s=90)
    result = cdp.call("Runtime.evaluate", returnByValue=True, expression="""JSON.stringify({
        imgs: Array.from(document.images).map(i => ({complete: i.complete,
              w: i.naturalWidth, h: i.naturalHeight, data: i.src.startsWith('data:image/png;')})),
        titles: Array.from(document.querySelectorAll('figure h3')).map(h => h.textContent),
        series: Array.from(document.querySelectorAll('figure[data-series]')).map(
              f => Number(f.dataset.maxSeries)),
        height: document.body.scrollHeight})""")
    info = json.loads(result["result"]["value"])
    shot = cdp.call("Page.captureScreenshot", format="png", captureBeyondViewport=False)
    errors = [e for e in cdp.events
              if e["method"] == "Runtime.exceptionThrown"
              or (e["method"] == "Runtime.consoleAPICalled"
                  and e["params"]["type"] in ("error", "assert"))
              or (e["method"] == "Log.entryAdded" and e["params"]["entry"]["level"] == "error")]
    cdp.sock.close()
    return errors, info, shot["data"]


def test_browser_check_catches_broken_pages(chromium, tmp_path):
    """Positive control: the checker sees a missing image, a bad PNG and console errors."""
    bad = tmp_path / "bad.html"
    bad.write_text('<html><body><img src="missing.png"><img src="data:image/png;base64,AAAA">'
                   '<script>console.error("boom"); undefinedFunction();</script></body></html>')
    errors, info, _ = _load_in_browser(chromium, bad)
    kinds = {e["method"] for e in errors}
    assert {"Runtime.exceptionThrown", "Runtime.consoleAPICalled", "Log.entryAdded"} <= kinds
    assert [im["w"] for im in info["imgs"]] == [0, 0]  # neither image decoded


def test_page_in_headless_chromium(report, chromium, tmp_path):
    html_path, _ = report
    errors, info, shot = _load_in_browser(chromium, html_path)
    (tmp_path / "report.png").write_bytes(base64.b64decode(shot))
    assert errors == []
    assert len(info["imgs"]) == _expected_images(html_path.parent)
    for im in info["imgs"]:  # every image decoded by the browser itself
        assert im["complete"] and im["data"] and im["w"] > 50 and im["h"] > 50, im
    for t in EXPECTED_TITLES:
        assert t in info["titles"]
    # no axis with more than 4 series, as the page says of every figure it shows
    assert len(info["series"]) >= 7 and max(info["series"]) <= 4
    assert info["height"] > 2400
    _decode_png_uri("data:image/png;base64," + shot)


def test_report_without_gl_says_why_instead_of_crashing(study_dir, tmp_path, monkeypatch):
    from landsight.studies.report import page as report_mod
    from landsight.studies.report import view3d

    d = tmp_path / "copy"
    shutil.copytree(study_dir, d, ignore=shutil.ignore_patterns("report", "report.html"))
    monkeypatch.setattr(view3d.sys, "executable", "/bin/false")  # the GL child process dies
    page = report_mod.build_report(d).read_text()
    assert '<div class="note">' in page and "could not be rendered" in page
    assert not list((d / "report").glob("view3d_*.png"))
    assert list((d / "report").glob("view3d_*.csv"))  # the numbers are still written
    assert page.count("<img ") == 8  # every figure but the 3-D view
