"""`scripts/campaign scaling <spec>`: runs the spec afresh on each LocalCluster size and, on the
largest, once more without branching; prints cases per minute (over the compute phase: first
submission to last recorded case) and the time branching saved, and writes scaling.json."""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from .runner import Options, Outcome, default_out, run_campaign
from .spec import load_spec


def _fresh_run(spec: Path, out: Path, workers: int, branch: bool) -> Outcome:
    shutil.rmtree(out, ignore_errors=True)
    return run_campaign(spec, out, Options(workers=workers, branch=branch, progress=False, report=False))


def _line(label: str, o: Outcome) -> str:
    rate = 60.0 * o.ran / o.compute_s if o.compute_s > 0 else float("nan")
    return (f"  {label:24s} {o.ran:5d} cases ({o.failed} failed) in {o.compute_s:7.1f} s: {rate:7.1f} cases/min "
            f"(wall {o.wall_s:.1f} s with cluster start and outputs)")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="campaign scaling", description=__doc__)
    ap.add_argument("spec")
    ap.add_argument("--workers", default="1,2", help="comma-separated LocalCluster sizes (default 1,2)")
    ap.add_argument("--out", help="folder for the runs (default out/campaign/<spec name>-scaling)")
    ap.add_argument("--no-branch-compare", action="store_true", help="skip the run without branching")
    args = ap.parse_args(argv)
    spec = Path(args.spec).resolve()
    name = load_spec(spec).name
    base = Path(args.out) if args.out else default_out(f"{name}-scaling")
    sizes = [int(w) for w in args.workers.split(",")]
    results, lines = {}, [f"campaign scaling: {name}"]
    for n in sizes:
        o = _fresh_run(spec, base / f"workers-{n}", n, branch=True)
        results[f"branched, {n} workers"] = o
        lines.append(_line(f"branched, {n} workers", o))
        print(lines[-1], flush=True)
    if not args.no_branch_compare:
        n = max(sizes)
        o = _fresh_run(spec, base / f"workers-{n}-no-branch", n, branch=False)
        results[f"from t = 0, {n} workers"] = o
        lines.append(_line(f"from t = 0, {n} workers", o))
        print(lines[-1], flush=True)
        branched = results[f"branched, {n} workers"]
        saved = o.compute_s - branched.compute_s
        lines.append(f"  branching saved {saved:.1f} s of {o.compute_s:.1f} s ({100 * saved / o.compute_s:.0f}%) "
                     f"on {n} workers")
        print(lines[-1])
    summary = {k: {"cases": o.ran, "failed": o.failed, "compute_s": o.compute_s, "wall_s": o.wall_s,
                   "workers": o.workers, "cases_per_min": 60.0 * o.ran / o.compute_s if o.compute_s else None}
               for k, o in results.items()}
    base.mkdir(parents=True, exist_ok=True)
    (base / "scaling.json").write_text(json.dumps({"campaign": name, "runs": summary, "lines": lines}, indent=2) + "\n")
    print(f"wrote {base / 'scaling.json'}", file=sys.stderr)
    return 0
