"""The run report: the Fig. 5 timeline read from an event log, the HTML
page built from a run folder, and (slow) Experiment 2's page opened in a
real headless Chromium."""

from __future__ import annotations

import io
import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

import pytest

from bt_exec import html_report, timeline
from bt_exec.cli import main
from core.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _change(t: float, kind: str, before: list[str], after: list[str], detail: str = "") -> dict[str, Any]:
    return {"t": t, "kind": kind, "text": "", "time": t, "detail": detail,
            "before": [b.split() for b in before], "after": [b.split() for b in after]}


#: A command's sequence, one behaviour performed, a repair in front, the
#: user's turn, then an intention in front of what is left.
EVENTS = [
    {"t": 0.5, "kind": "command", "text": '"Make me a cereal"'},
    _change(0.8, "received", [], ["a grasp a", "a release a", "b grasp b"], "command"),
    {"t": 1.0, "kind": "started", "text": "a grasp a", "behaviour": ["a", "grasp", "a"]},
    {"t": 3.0, "kind": "finished", "text": "a grasp a", "behaviour": ["a", "grasp", "a"]},
    _change(3.0, "performed", ["a grasp a", "a release a", "b grasp b"], ["a release a", "b grasp b"], "a grasp a"),
    {"t": 3.1, "kind": "repair", "text": "b grasp b: insert c grasp c"},
    _change(3.1, "repair inserted", ["a release a", "b grasp b"], ["c grasp c", "a release a", "b grasp b"]),
    {"t": 4.0, "kind": "pause", "text": "the user acts"},
    {"t": 4.5, "kind": "user", "text": "d grasp d", "behaviour": ["d", "grasp", "d"]},
    {"t": 6.0, "kind": "resume", "text": "still"},
    _change(6.2, "received", ["c grasp c", "a release a", "b grasp b"],
            ["d release d", "c grasp c", "a release a", "b grasp b"], "intention"),
    {"t": 6.5, "kind": "started", "text": "d release d", "behaviour": ["d", "release", "d"]},
]


def test_the_timeline_follows_each_behaviours_source_through_every_change() -> None:
    tl = timeline.from_events(EVENTS)
    assert [s.change for s in tl.states] == ["received", "performed", "repair inserted", "received"]
    last = tl.states[-1].items
    assert [(i.behaviour, i.source) for i in last] == [
        ("d release d", "intention"), ("c grasp c", "repair"), ("a release a", "command"), ("b grasp b", "command")]
    assert [(s.text, s.outcome) for s in tl.executing] == [("a grasp a", "finished"), ("d release d", "running")]
    assert tl.turns == [(4.0, 6.0)] and tl.user == [(4.5, "d grasp d")]
    assert [k for _, k, _ in tl.marks] == ["command", "repair"]


def test_two_copies_of_a_behaviour_keep_their_own_sources() -> None:
    events = [_change(0.0, "received", [], ["x push x"], "command"),
              _change(1.0, "received", ["x push x"], ["x push x", "x push x"], "intention")]
    items = timeline.from_events(events).states[-1].items
    assert [i.source for i in items] == ["command", "intention"]


def _run_folder(tmp_path: Path, events: list[dict[str, Any]] = EVENTS) -> Path:
    (tmp_path / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events), encoding="utf-8")
    report = {"scenario": "tiny", "success": False, "sim_time_s": 7.0, "wall_time_s": 1.0,
              "expectations": [{"expectation": "hands empty", "ok": False, "detail": "still held: d"}],
              "time_share": {"physics": 0.4}}
    (tmp_path / "report.json").write_text(json.dumps(report), encoding="utf-8")
    return tmp_path


def test_the_run_page_is_one_self_contained_file(tmp_path: Path) -> None:
    page = html_report.run_page(_run_folder(tmp_path))
    html = page.read_text(encoding="utf-8")
    assert 'id="timeline"' in html and "data:image/png;base64," in html
    assert "http://" not in html.replace("http://www.w3.org/2000/svg", "") and "https://" not in html
    assert "FAILED" in html and "still held: d" in html and (tmp_path / "timeline.png").exists()


def test_report_without_events_names_what_is_missing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "events.jsonl" in err[0] and "bt-exec run --out" in err[0]
    assert main(["report", str(tmp_path / "nowhere")]) == 2


@pytest.mark.parametrize(("text", "where"), [("{not json\n", ":1"), ('{"t": 1}\n', ":1"), ("[1, 2]\n", ":1"),
                                             ('{"t": 0, "kind": "x"}\n\n"just a string"\n', ":3"),
                                             ('{"t": 0, "kind": "x"}\n{"t": NaN, "kind": "x"}\n', ":2"),
                                             ('{"t": -1, "kind": "x"}\n', ":1"), ('{"t": true, "kind": "x"}\n', ":1")])
def test_a_broken_event_log_is_one_line_naming_the_line(tmp_path: Path, text: str, where: str) -> None:
    (tmp_path / "events.jsonl").write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        html_report.run_page(tmp_path)
    assert f"events.jsonl{where}" in str(err.value) and "\n" not in str(err.value)


def test_an_event_log_that_is_not_utf8_is_bad_input(tmp_path: Path) -> None:
    (tmp_path / "events.jsonl").write_bytes('{"t": 0, "kind": "é"}'.encode("utf-16"))
    with pytest.raises(InputError, match="UTF-8"):
        html_report.run_page(tmp_path)


def _blank(png: bytes) -> bool:
    from PIL import Image, ImageStat

    with Image.open(io.BytesIO(png)) as img:
        stat = ImageStat.Stat(img.convert("L"))
        return bool(stat.stddev[0] < 5.0 or len(img.convert("RGB").getcolors(1 << 20) or []) < 8)


@pytest.mark.slow
def test_experiment2s_page_renders_in_a_real_browser(tmp_path: Path) -> None:
    if CHROMIUM is None:
        if os.environ.get("BT_EXEC_REQUIRE_BROWSER") == "1":
            pytest.fail("no chromium on this machine (apt-get install chromium)")
        pytest.skip("no chromium on this machine (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    from bt_exec.runner import ScenarioRunner
    from bt_exec.scenario import load_scenario

    path = ROOT / "scenarios" / "experiment2.yaml"
    runner = ScenarioRunner(load_scenario(path), str(path), out=tmp_path, snapshots=True)
    try:
        assert runner.run().success
    finally:
        runner.close()
    assert main(["report", str(tmp_path)]) == 0
    page_path = tmp_path / "report.html"
    size_mb = page_path.stat().st_size / 2**20
    assert size_mb < 5, f"{size_mb:.1f} MB"
    problems: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type in (
                "error", "warning") else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("request", lambda r: problems.append(f"request: {r.url}") if not r.url.startswith(
                ("file:", "data:")) else None)
            t0 = time.perf_counter()
            page.goto(page_path.as_uri(), wait_until="load")
            rendered_s = time.perf_counter() - t0
            for selector in ("#timeline", "img.snapshot"):
                img = page.locator(selector).first
                assert page.evaluate("(el) => el.complete && el.naturalWidth > 0", img.element_handle()), selector
                assert not _blank(img.screenshot()), f"{selector} renders blank"
            assert page.locator("img.snapshot").count() == 20
            assert page.locator("svg rect").count() > 10  # the tree
        finally:
            browser.close()
    assert not problems, problems
    print(f"Experiment 2's report: {size_mb:.2f} MB, loaded and rendered in {rendered_s:.2f} s")
