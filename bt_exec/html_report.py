"""One self-contained HTML page per run folder (and per batch folder): every
image inline as a data URI, no scripts, no network, so the page can be
mailed or archived as one file.

A run page: the scenario and its verdict, the expectations, the sequence
timeline of the paper's Fig. 5 (`timeline.py`), the scheduler's changes,
a strip of the snapshots at behaviour boundaries, the tree as SVG and the
shares of wall time.  A batch page: the pass rate per scenario, the failure
classes with links to each failed run's page, and the wall and sim time
distributions.
"""

from __future__ import annotations

import base64
import io
import json
import statistics
from collections import Counter, defaultdict
from html import escape
from pathlib import Path
from typing import Any

from bt_exec import timeline
from core.errors import InputError

PAGE = "report.html"
THUMB = (240, 180)
CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}
h1{font-size:1.4em;margin-bottom:.2em} h2{font-size:1.1em;margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;font-size:.9em} td,th{padding:.2em .6em;border-bottom:1px solid #eee;text-align:left}
.ok{color:#2b8a3e;font-weight:bold} .fail{color:#c92a2a;font-weight:bold} .muted{color:#777}
.strip{display:flex;flex-wrap:wrap;gap:6px} .strip figure{margin:0;width:240px;font-size:.75em}
.strip img{width:240px;height:180px;border:1px solid #ccc} img.wide{width:100%;border:1px solid #ddd}
.bar{background:#4a90d9;height:.9em;display:inline-block;vertical-align:middle}
.tree{overflow-x:auto;border:1px solid #ddd;padding:4px}
"""


def run_page(run_dir: str | Path) -> Path:
    """Write `report.html` into a run folder (`bt-exec run --out DIR`) and return its path."""
    folder = _folder(run_dir)
    events = timeline.read_events(folder / "events.jsonl")
    report = _run_report(folder / "report.json")
    tl = timeline.from_events(events)
    png = folder / "timeline.png"
    if not png.exists():
        timeline.draw(tl, png, title=str(report.get("scenario", folder.name)))
    body = [_header(folder, report, tl), _expectations(report),
            "<h2>Sequence timeline (paper Fig. 5)</h2>",
            f'<img class="wide" id="timeline" alt="sequence timeline" src="{_data_uri(png)}">',
            _changes(tl), _snapshots(folder), _tree(folder), _shares(report)]
    return _write(folder / PAGE, str(report.get("scenario", folder.name)), body)


def batch_page(batch_dir: str | Path) -> Path:
    """Write `report.html` into a batch folder (`bt-exec batch --out DIR`),
    with a page for every failed run it links to."""
    folder = _folder(batch_dir)
    summary = _json(folder / "summary.json", required=True)
    runs = summary.get("runs")
    if not isinstance(runs, list):
        raise InputError(str(folder / "summary.json"), "runs", "expected a list of runs")
    for i, r in enumerate(runs):
        if not isinstance(r, dict):
            raise InputError(str(folder / "summary.json"), f"runs[{i}]", "expected an object per run")
        for key in ("wall_s", "sim_time_s"):
            if r.get(key) is not None:
                _seconds(folder / "summary.json", f"runs[{i}].{key}", r[key])
    per: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        per[str(r.get("scenario"))].append(r)
    rows = "".join(
        f"<tr><td>{escape(name)}</td><td>{sum(bool(r.get('success')) for r in rs)}/{len(rs)}</td>"
        f"<td>{100 * sum(bool(r.get('success')) for r in rs) / len(rs):.0f} %</td></tr>" for name, rs in sorted(per.items()))
    classes: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        if not r.get("success"):
            classes[str(r.get("failure_class") or "unknown")].append(r)
    failed = []
    for cls, rs in sorted(classes.items(), key=lambda kv: -len(kv[1])):
        links = []
        for r in rs:
            label = escape(f"{r.get('scenario')} seed {r.get('seed')} layout {r.get('layout')}")
            page = _failed_run_page(folder, r)
            links.append(f'<li><a href="{escape(page)}">{label}</a></li>' if page else f"<li>{label}</li>")
        failed.append(f"<h3>{escape(cls)} ({len(rs)})</h3><ul>{''.join(links)}</ul>")
    ok = sum(bool(r.get("success")) for r in runs)
    body = [f"<h1>Batch: {ok}/{len(runs)} runs succeeded</h1>",
            f'<p class="muted">{escape(str(folder))}</p>',
            "<h2>Pass rate per scenario</h2>",
            f"<table><tr><th>scenario</th><th>passed</th><th>rate</th></tr>{rows}</table>",
            "<h2>Failure classes</h2>" + ("".join(failed) or "<p>none</p>"),
            "<h2>Wall and sim time</h2>", _distributions(runs)]
    return _write(folder / PAGE, "batch", body)


# -- pieces ------------------------------------------------------------------------
def _folder(path: str | Path) -> Path:
    folder = Path(path)
    if not folder.is_dir():
        raise InputError(str(folder), "", "expected a run folder (bt-exec run --out DIR) or a batch folder")
    return folder


def _json(path: Path, *, required: bool) -> dict[str, Any]:
    if not path.exists():
        if required:
            raise InputError(str(path), "", "expected the batch's summary.json (write one with bt-exec batch --out DIR)")
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(str(path), "", f"expected a readable JSON file ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise InputError(str(path), "", "expected a JSON object")
    return data


#: The fields of a run's report.json the page reads, and their JSON types.
_REPORT_FIELDS: dict[str, tuple[type, ...]] = {
    "scenario": (str,), "success": (bool,), "expectations": (list,), "sim_time_s": (int, float),
    "wall_time_s": (int, float), "interrupted": (bool,), "provenance": (dict,), "time_share": (dict,),
}


def _run_report(path: Path) -> dict[str, Any]:
    """A run's report.json ({} when the run wrote none), its fields checked:
    a page drawn from a damaged report would show a verdict the run never had."""
    report = _json(path, required=False)
    if not report and path.exists():
        raise InputError(str(path), "", "expected a run's report (scenario, success, expectations), got an empty object")
    for key, types in _REPORT_FIELDS.items():
        if key in report and (not isinstance(report[key], types) or (isinstance(report[key], bool) and bool not in types)):
            raise InputError(str(path), key, f"expected {' or '.join(t.__name__ for t in types)}, "
                                             f"got {type(report[key]).__name__}")
    if report and ("scenario" not in report or "success" not in report):
        raise InputError(str(path), "", "expected a run's report with scenario and success (bt-exec run --out DIR)")
    for i, e in enumerate(report.get("expectations", [])):
        if not isinstance(e, dict) or not isinstance(e.get("expectation"), str) or not isinstance(e.get("ok"), bool):
            raise InputError(str(path), f"expectations[{i}]", "expected an object with expectation (text) and ok (bool)")
    for key in ("sim_time_s", "wall_time_s"):
        if key in report:
            _seconds(path, key, report[key])
    if any(not timeline.is_time(v) or v > 1 for v in report.get("time_share", {}).values()):
        raise InputError(str(path), "time_share", "expected fractions of wall time (numbers from 0 to 1)")
    return report


def _seconds(path: Path, field: str, value: object) -> None:
    """A time a run or a batch wrote must be one (`timeline.is_time`): NaN would draw an empty chart."""
    if not timeline.is_time(value):
        raise InputError(str(path), field, f"expected a finite number of seconds, 0 or more, got {value!r}")


def _header(folder: Path, report: dict[str, Any], tl: timeline.Timeline) -> str:
    if not report:
        verdict = '<span class="fail">no report.json: the run did not finish</span>'
    elif report.get("success"):
        verdict = '<span class="ok">success</span>'
    else:
        verdict = '<span class="fail">FAILED</span>' + (" (interrupted)" if report.get("interrupted") else "")
    name = escape(str(report.get("scenario", folder.name)))
    facts = [f"{report.get('sim_time_s', tl.end)} s sim"]
    if "wall_time_s" in report:
        facts.append(f"{report['wall_time_s']} s wall")
    facts += [f"{len(tl.executing)} behaviours", f"{sum(m[1] == 'repair' for m in tl.marks)} repairs",
              f"{len(tl.turns)} user turns"]
    prov = report.get("provenance") or {}
    prov_text = ", ".join(f"{k} {str(v)[:12]}" for k, v in prov.items() if v is not None)
    return (f"<h1>{name}: {verdict}</h1><p>{escape('; '.join(facts))}</p>"
            f'<p class="muted">{escape(prov_text)}</p>')


def _expectations(report: dict[str, Any]) -> str:
    rows = []
    for e in report.get("expectations", []):
        mark = '<td class="ok">ok</td>' if e.get("ok") else '<td class="fail">FAIL</td>'
        rows.append(f"<tr>{mark}<td>{escape(str(e.get('expectation')))}</td>"
                    f"<td class=\"muted\">{escape(str(e.get('detail') or ''))}</td></tr>")
    table = "<table><tr><th></th><th>expectation</th><th>detail</th></tr>" + "".join(rows) + "</table>"
    return "<h2>Expectations</h2>" + (table if rows else "<p class=\"muted\">none recorded</p>")


def _changes(tl: timeline.Timeline) -> str:
    rows = "".join(f"<tr><td>{s.t:.2f}</td><td>{escape(s.change)}</td><td>{escape(s.detail)}</td>"
                   f"<td>{len(s.items)}</td></tr>" for s in tl.states)
    return ("<details><summary>Every change of the sequence</summary><table><tr><th>t (s)</th><th>change</th>"
            f"<th>detail</th><th>length</th></tr>{rows}</table></details>")


def _snapshots(folder: Path) -> str:
    shots = sorted((folder / "snapshots").glob("*.png"))
    if not shots:
        return '<h2>Snapshots</h2><p class="muted">none (run with --snapshots)</p>'
    figs = []
    for shot in shots:
        caption = escape(shot.stem.split("_", 1)[-1].replace("_", " "))
        figs.append(f'<figure><img class="snapshot" alt="{caption}" src="{_thumbnail(shot)}">'
                    f"<figcaption>{caption}</figcaption></figure>")
    return f"<h2>Snapshots at behaviour boundaries</h2><div class=\"strip\">{''.join(figs)}</div>"


def _tree(folder: Path) -> str:
    svg = folder / "tree.svg"
    if svg.exists():
        text = svg.read_text(encoding="utf-8")
        if "<svg" in text:
            return f'<h2>The behaviour tree</h2><div class="tree">{text[text.index("<svg"):]}</div>'
    return '<h2>The behaviour tree</h2><p class="muted">no tree.svg in the run folder</p>'


def _shares(report: dict[str, Any]) -> str:
    shares = report.get("time_share") or {}
    if not shares:
        return ""
    rows = "".join(f'<tr><td>{escape(k)}</td><td><span class="bar" style="width:{400 * float(v):.0f}px"></span> '
                   f"{100 * float(v):.1f} %</td></tr>" for k, v in shares.items())
    return ("<h2>Shares of wall time</h2><p class=\"muted\">worker time overlaps the ticks: shares need not add to 1"
            f"</p><table>{rows}</table>")


def _distributions(runs: list[dict[str, Any]]) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 2.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, key, label in ((axes[0], "wall_s", "wall time per run (s)"), (axes[1], "sim_time_s", "sim time per run (s)")):
        values = [float(r[key]) for r in runs if isinstance(r.get(key), int | float)]
        ax.hist(values or [0.0], bins=min(20, max(3, len(values))), color="#4a90d9")
        ax.set_xlabel(label)
        if values:
            ax.set_title(f"median {statistics.median(values):.1f}, max {max(values):.1f}", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    counts = Counter(str(r.get("failure_class") or "success") for r in runs)
    text = ", ".join(f"{k}: {v}" for k, v in counts.most_common())
    return (f'<img class="wide" id="distributions" alt="time distributions" src="data:image/png;base64,'
            f'{base64.b64encode(buf.getvalue()).decode()}"><p>{escape(text)}</p>')


def _failed_run_page(batch: Path, run: dict[str, Any]) -> str | None:
    """The failed run's own page, written when its folder holds events; its link relative to the batch page."""
    run_dir = run.get("run_dir")
    if not isinstance(run_dir, str):
        return None
    folder = Path(run_dir) if Path(run_dir).is_absolute() else batch / run_dir
    if not (folder / "events.jsonl").exists():
        return None
    page = run_page(folder)
    try:
        return str(page.relative_to(batch))
    except ValueError:
        return page.as_uri()


def _data_uri(png: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(png.read_bytes()).decode()


def _thumbnail(png: Path) -> str:
    """A JPEG thumbnail: twenty full-size PNGs would make a page of megabytes."""
    from PIL import Image

    with Image.open(png) as img:
        small = img.convert("RGB")
        small.thumbnail(THUMB)
        buf = io.BytesIO()
        small.save(buf, format="JPEG", quality=80)
    return "data:image/jpeg;base64," + base64.b64encode(buf.getvalue()).decode()


def _write(path: Path, title: str, body: list[str]) -> Path:
    html = ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{escape(title)}</title><style>{CSS}</style></head><body>" + "\n".join(body) + "</body></html>")
    try:
        path.write_text(html, encoding="utf-8")
    except OSError as exc:
        raise InputError(str(path), "", f"expected a folder this user can write ({exc.strerror or exc})") from None
    return path
