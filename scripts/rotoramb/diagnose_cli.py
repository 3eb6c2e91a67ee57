"""The command line of scripts/diagnose: diagnose a recording against a campaign database, or run
the blind validation (`validate`)."""

from __future__ import annotations

import argparse
import base64
import html
import json
import sys
from pathlib import Path

import numpy as np

from . import fmus
from .diagnosis import Database, DatabaseError, Diagnosis, diagnose_recording, text_lines
from .recording import RecordingError, read_recording

EXAMPLES = fmus.ROOT / "examples" / "campaigns"
REDUCED = {"specs": [EXAMPLES / "diagnosis-small.toml"], "cases": [30]}
FULL = {"specs": [EXAMPLES / "test-stand-db.toml", EXAMPLES / "rsm-db.toml"], "cases": [100, 100]}


def main(argv: list[str], doc: str) -> int:
    if argv and argv[0] == "validate":
        return validate_main(argv[1:])
    ap = argparse.ArgumentParser(prog="diagnose", description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", help="CSV or Parquet recording (docs/diagnosis.md)")
    ap.add_argument("--db", required=True, help="a campaign's output folder (signatures.parquet, campaign.json)")
    ap.add_argument("--machine", help="the machine file (default: the campaign's)")
    ap.add_argument("--json", action="store_true", help='print {"hypotheses": [{"fault", "target", "severity", "score"}, ...]}')
    ap.add_argument("--out", help="write features.png and diagnosis.html into this folder")
    ap.add_argument("--top", type=int, default=5, help="hypotheses printed (default 5)")
    args = ap.parse_args(argv)
    try:
        db = Database.load(args.db, args.machine)
        rec = read_recording(args.recording)
        d, measured = diagnose_recording(rec, db)
    except (RecordingError, DatabaseError) as e:
        print(f"diagnose: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(d.to_json(), indent=2))
    else:
        print("\n".join(text_lines(d, args.top)))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        png = write_png(out / "features.png", d)
        page = write_html(out / "diagnosis.html", d, db, args.recording, png)
        if not args.json:
            print(f"wrote {png} and {page}")
    return 0


def _figure(d: Diagnosis):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(d.features)
    x = np.array([d.features[n] for n in names])
    sig = np.array([d.sigma[n] for n in names])
    healthy = d.templates["healthy"]
    phase = np.array(["phase_deg" in n for n in names])

    def z(v):
        r = v - healthy
        r[phase] = (r[phase] + 180) % 360 - 180
        return r / sig

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(max(8, 0.22 * len(names)), 8), dpi=90,
                                 gridspec_kw={"height_ratios": [3, 1.4]})
    pos = np.arange(len(names))
    if d.nearby is not None and len(d.nearby):
        for row in d.nearby:
            ax.plot(pos, np.clip(z(row.copy()), -50, 50), ".", color="#bbbbbb", ms=3)
    ax.plot(pos, np.clip(z(d.templates["best"].copy()), -50, 50), "s", color="#1f77b4", ms=5, label="best hypothesis")
    ax.plot(pos, np.clip(z(x.copy()), -50, 50), "o", color="#d62728", ms=5, label="recording")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xticks(pos, names, rotation=90, fontsize=6)
    ax.set_ylabel("(feature - healthy) / sigma  (clipped at 50)")
    ax.set_title(f"features at {d.speed_rpm:.0f} rpm against the database (grey: its cases at the nearest speed)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    top = d.hypotheses[:10]
    labels = [f"{h['fault']} {h['target']} {h['severity']:.3g}" for h in top]
    bx.barh(range(len(top))[::-1], [h["score"] for h in top], color="#1f77b4")
    bx.set_yticks(range(len(top))[::-1], labels, fontsize=7)
    bx.set_xlim(0, 1)
    bx.set_xlabel("score (posterior)" + ("" if d.fits else ": no hypothesis fits"))
    fig.tight_layout()
    return fig


def write_png(path: Path, d: Diagnosis) -> Path:
    from .plots import save

    return save(_figure(d), path)


def write_html(path: Path, d: Diagnosis, db: Database, recording: str, png: Path) -> Path:
    """One self-contained page in the campaign report's style: the verdict, the hypotheses
    (sortable), the figure (embedded), the features with their sigma."""
    from .campaign.report import _SCRIPT, _STYLE

    uri = "data:image/png;base64," + base64.b64encode(Path(png).read_bytes()).decode()
    verdict = ("no hypothesis fits" if not d.fits else
               f"{d.hypotheses[0]['fault']} {d.hypotheses[0]['target']} severity {d.hypotheses[0]['severity']:g}")
    heads = ["#", "fault", "target", "severity", "score", "chi2", "load"]
    rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in (
        i, h["fault"], h["target"], f"{h['severity']:g}", f"{h['score']:.4g}", f"{h['chi2']:.4g}",
        ", ".join(f"{k} {v:g}" for k, v in h["load"].items()))) + "</tr>" for i, h in enumerate(d.hypotheses[:30], 1))
    head = "".join(f"<th data-col='{i}' title='click to sort'>{h}</th>" for i, h in enumerate(heads))
    feat = "".join(f"<tr><td>{html.escape(n)}</td><td>{v:.6g}</td><td>{d.sigma[n]:.3g}</td></tr>" for n, v in d.features.items())
    page = f"""<!DOCTYPE html>
<html lang="en" data-images="pending">
<head><meta charset="utf-8"><title>Diagnosis of {html.escape(Path(recording).name)}</title>
<style>{_STYLE}</style></head>
<body>
<h1>Diagnosis: {html.escape(Path(recording).name)}</h1>
<table class="facts">
<tr><th>verdict</th><td>{html.escape(verdict)}</td></tr>
<tr><th>database</th><td>{html.escape(db.name)} ({len(db.table)} cases)</td></tr>
<tr><th>speed</th><td>{d.speed_rpm:.2f} rpm</td></tr>
<tr><th>features</th><td>{d.n_features}; chi-square threshold {d.chi2_threshold:.1f}; best chi2 {d.closest['chi2']:.1f}</td></tr>
</table>
<h2>Hypotheses</h2>
<div class="scroll"><table id="signatures"><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table></div>
<h2>Features against the database</h2>
<p id="image-check">images loaded: not checked</p>
<figure><img alt="features" src="{uri}"><figcaption>The recording (red), the best hypothesis (blue) and the
database's cases at the nearest speed (grey), each relative to the healthy template in units of sigma.</figcaption></figure>
<h2>Features (feature space) and their sigma</h2>
<table><thead><tr><th>feature</th><th>value</th><th>sigma</th></tr></thead><tbody>{feat}</tbody></table>
<script>{_SCRIPT}</script>
</body>
</html>
"""
    path.write_text(page)
    return path


def validate_main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="diagnose validate",
                                 description="Blind validation: database campaigns, a test set they never saw, its diagnoses.")
    ap.add_argument("--full", action="store_true", help="the test stand and RSM databases and 200 blind cases "
                    "(default: the reduced version, diagnosis-small.toml and 30 cases)")
    ap.add_argument("--cases", type=int, nargs="+", help="blind cases per database spec")
    ap.add_argument("--seed", type=int, default=11, help="the test set's seed (default 11, the first blind set of docs/diagnosis.md)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", help="output folder (default out/diagnosis-validation[-full])")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    from .validation import validate_blind

    plan = FULL if args.full else REDUCED
    cases = args.cases or plan["cases"]
    out = Path(args.out) if args.out else fmus.ROOT / "out" / ("diagnosis-validation-full" if args.full else "diagnosis-validation")
    s = validate_blind(plan["specs"], cases, args.seed, out, args.workers, progress=not args.no_progress)
    for name, info in s["databases"].items():
        print(f"database {name}: {info['cases']} cases ({info['ok']} ok, {info['failed']} failed), {info['ran_now']} run now, "
              f"{info['cases_per_minute'] or 0:.0f} cases/min, branching saved {info['branching_saved_worker_s']:.0f} worker s "
              f"of {info['case_worker_s'] + info['run_in_worker_s']:.0f}")
    for name, info in s["test"].items():
        print(f"blind test {name}: {info['cases']} cases, {info['mean_case_s']:.1f} s each (variant export, run from t = 0, "
              f"recording): {info['cases_per_minute']:.1f} cases/min on {args.workers} workers")
    r = s["result"]
    print(f"kind and location right: {100 * r['kind_location_right']:.1f}% of {r['fault_cases']} fault cases; severity within "
          f"one level: {100 * r['severity_within_one_level']:.1f}%; healthy called healthy: "
          f"{100 * r['healthy_called_healthy']:.1f}% of {r['healthy_cases']}; no fit: {r['no_fit']}")
    print((out / "confusion.md").read_text())
    print(f"wrote {out}/ (validation.json, results.csv, confusion.png, confusion.md)")
    return 0
