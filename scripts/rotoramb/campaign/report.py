"""The campaign's report: one self-contained HTML page (report.html) with

- the counts and timings;
- the signature table (parameters, status and the main columns per AMB), sortable by clicking a
  column header (a small script, no external file);
- per fault (at the first operating point, its most severe case) a figure beside the healthy
  case: the displacement spectrum of y and z and the orbit at each radial AMB.

The figures are PNGs embedded as data: URIs. When the page has loaded, a script checks that every
image decoded (naturalWidth > 0) and writes the result into `#image-check` and the `<html>`
attribute `data-images` ("<loaded>/<total>"), which the tests read back from a headless browser.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import Plan
from .store import TraceStore

MAIN_COLUMNS = ("disp_1x_y_amp", "disp_1x_y_phase_deg", "disp_2x_y_amp", "cur_1x_y_amp", "disp_mean_y",
                "subsync_rms_y_um", "ellipticity", "whirl", "touchdowns")
HEALTHY_COLOUR = "#7f7f7f"
FAULT_COLOUR = "#d62728"


def write_report(plan: Plan, df: pd.DataFrame, out: Path, summary: dict) -> Path:
    traces = TraceStore(out / "traces")
    ids = plan.report_case_ids()
    by_id = {c.id: c for c in plan.cases}
    healthy = next((i for i in ids if by_id[i].params["kind"] == "healthy"), None)
    healthy_trace = traces.load(healthy) if healthy else None
    figures = []
    for cid in ids:
        case = by_id[cid]
        if cid == healthy:
            continue
        tr = traces.load(cid)
        if tr is None or healthy_trace is None:
            continue
        title = _case_title(case.params)
        figures.append((title, _figure_png(tr, healthy_trace, title, case.omega)))
    page = _page(plan, df, summary, figures)
    path = out / "report.html"
    path.write_text(page)
    return path


def _case_title(p: dict) -> str:
    target = f" {p['target']}" if p["target"] else ""
    ops = ", ".join(f"{k} {v:g}" for k, v in p.items() if k not in ("fault", "kind", "target", "severity"))
    return f"{p['fault']}{target}, severity {p['severity']:g} ({ops})"


def _figure_png(tr: dict, healthy: dict, title: str, omega: float) -> str:
    """Rows: radial AMBs; columns: spectrum y, spectrum z, orbit; the fault in red over the
    healthy case in grey. Returns the PNG as a data: URI."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ambs = sorted({k.split(".")[0] for k in tr if k.endswith(".spectrum")}, key=lambda a: list(tr).index(f"{a}.y.spectrum"))
    fig, axes = plt.subplots(len(ambs), 3, figsize=(11, 3.0 * len(ambs)), dpi=80, squeeze=False)
    f_rot = omega / (2 * math.pi)
    for row, amb in zip(axes, ambs):
        for ax, axis in zip(row[:2], ("y", "z")):
            for data, colour, label in ((healthy, HEALTHY_COLOUR, "healthy"), (tr, FAULT_COLOUR, "fault")):
                ax.semilogy(data["frequency_hz"] / f_rot, np.maximum(data[f"{amb}.{axis}.spectrum"], 1e-12) * 1e6,
                            color=colour, lw=1.2, label=label)
            ax.set_title(f"{amb}.{axis}: displacement spectrum", fontsize=9)
            ax.set_xlabel("order (f / f_rot)")
            ax.set_ylabel("amplitude (um)")
            ax.grid(True, alpha=0.3)
        orbit = row[2]
        for data, colour, label in ((healthy, HEALTHY_COLOUR, "healthy"), (tr, FAULT_COLOUR, "fault")):
            orbit.plot(data[f"{amb}.y.orbit"] * 1e6, data[f"{amb}.z.orbit"] * 1e6, color=colour, lw=1.2, label=label)
        orbit.set_aspect("equal", adjustable="datalim")
        orbit.set_title(f"{amb}: orbit", fontsize=9)
        orbit.set_xlabel("y (um)")
        orbit.set_ylabel("z (um)")
        orbit.grid(True, alpha=0.3)
        orbit.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _shown_columns(df: pd.DataFrame) -> list[str]:
    params = list(df.columns[:list(df.columns).index("error") + 1])
    shown = [c for c in df.columns if "." in c and c.split(".", 1)[1] in MAIN_COLUMNS]
    return params + shown


def _cell(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return f"{v:.6g}"
    return html.escape(str(v))


def _table_html(df: pd.DataFrame) -> str:
    cols = _shown_columns(df)
    head = "".join(f"<th data-col='{i}' title='click to sort'>{html.escape(c)}</th>" for i, c in enumerate(cols))
    body = []
    for _, r in df[cols].iterrows():
        cls = " class='failed'" if r["status"] == "failed" else ""
        body.append(f"<tr{cls}>" + "".join(f"<td>{_cell(r[c])}</td>" for c in cols) + "</tr>")
    return f"<table id='signatures'><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


_STYLE = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; font-size: 12px; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #eef; cursor: pointer; position: sticky; top: 0; }
tr.failed td { background: #fdd; }
.scroll { max-height: 32em; overflow: auto; border: 1px solid #aaa; }
figure { margin: 1em 0; }
img { max-width: 100%; }
#image-check { color: #555; font-size: 12px; }
"""

_SCRIPT = """
function sortBy(th) {
  const table = th.closest('table'), body = table.tBodies[0], col = +th.dataset.col;
  const asc = th.dataset.order !== 'asc';
  th.dataset.order = asc ? 'asc' : 'desc';
  const key = tr => { const t = tr.cells[col].textContent; const x = parseFloat(t); return isNaN(x) ? t : x; };
  const rows = Array.from(body.rows);
  rows.sort((a, b) => { const x = key(a), y = key(b);
    const c = (typeof x === typeof y) ? (x < y ? -1 : x > y ? 1 : 0) : (typeof x === 'number' ? -1 : 1);
    return asc ? c : -c; });
  rows.forEach(r => body.appendChild(r));
}
document.querySelectorAll('#signatures th').forEach(th => th.addEventListener('click', () => sortBy(th)));
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const ok = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  document.documentElement.dataset.images = ok + '/' + imgs.length;
  document.getElementById('image-check').textContent = 'images loaded: ' + ok + ' of ' + imgs.length;
});
"""


def _page(plan: Plan, df: pd.DataFrame, summary: dict, figures: list[tuple[str, str]]) -> str:
    t = summary["timings"]
    facts = [("machine", Path(summary["machine"]).name), ("cases", summary["cases"]), ("ok", summary["ok"]),
             ("failed", summary["failed"]), ("pending", summary["pending"]), ("run-in groups", summary["groups"]),
             ("worker time in cases", f"{t['case_worker_s']:.1f} s"),
             ("worker time in run-ins", f"{t['run_in_worker_s']:.1f} s"),
             ("run-in time saved by branching", f"{t['branching_saved_worker_s']:.1f} s")]
    s = plan.spec.settings
    facts.append(("settings", f"{s.amplifier} amplifier, run-in {s.run_in} s, then {s.duration} s, settle {s.settle} s"))
    fact_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in facts)
    figs = "".join(f"<figure><img alt='{html.escape(title)}' src='{uri}'><figcaption>{html.escape(title)}: "
                   f"fault (red) beside the healthy case (grey)</figcaption></figure>" for title, uri in figures)
    return f"""<!DOCTYPE html>
<html lang="en" data-images="pending">
<head><meta charset="utf-8"><title>Signature campaign {html.escape(plan.spec.name)}</title>
<style>{_STYLE}</style></head>
<body>
<h1>Signature campaign: {html.escape(plan.spec.name)}</h1>
<table class="facts">{fact_html}</table>
<h2>Signatures</h2>
<p>One row per case; per radial AMB the main columns (the full table is in signatures.parquet and
signatures.csv). Amplitudes in um (displacement) and A (control current), phases in degrees.
Click a column header to sort.</p>
<div class="scroll">{_table_html(df)}</div>
<h2>Spectra and orbits per fault</h2>
<p id="image-check">images loaded: not checked</p>
{figs or "<p>No fault case with a trace yet.</p>"}
<script>{_SCRIPT}</script>
</body>
</html>
"""
