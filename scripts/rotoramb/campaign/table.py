"""The campaign's table (one row per case, in the spec's order: the case's parameters, its
status and error, then `<amb>.<signature column>` for every radial AMB), written as
signatures.parquet and signatures.csv (floats in full precision), and campaign.json (counts and
timings, with the run-in time that branching saved)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from .spec import Plan


def table(plan: Plan, records: dict[str, dict]) -> pd.DataFrame:
    """The table of the cases recorded so far (a case not yet run has status "pending")."""
    rows, sig_cols = [], []
    for c in plan.cases:
        rec = records.get(c.id, {})
        sig = rec.get("signature", {})
        for k in sig:
            if k not in sig_cols:
                sig_cols.append(k)
        rows.append({"case_id": c.id, **c.params, "status": rec.get("status", "pending"),
                     "error": rec.get("error", ""), **sig})
    param_cols = ["case_id", *plan.cases[0].params.keys(), "status", "error"]
    return pd.DataFrame(rows, columns=param_cols + sig_cols)


def timings(plan: Plan, records: dict[str, dict], run_ins: list[dict]) -> dict:
    """Time spent per case and per run-in (worker seconds), and what branching saved: each case
    beyond the first of its group would otherwise have computed the group's run-in again."""
    run_in_s = {e["run_in"]: e["elapsed_s"] for e in run_ins}
    case_s = [r["elapsed_s"] for r in records.values() if r.get("status") == "ok" and "elapsed_s" in r]
    per_group: dict[str, int] = {}
    for c in plan.cases:
        rec = records.get(c.id, {})
        if rec.get("branched") and rec.get("status") == "ok":
            per_group[c.group.id] = per_group.get(c.group.id, 0) + 1
    saved = sum(run_in_s[g] * (n - 1) for g, n in per_group.items() if g in run_in_s and n > 1)
    return {"case_worker_s": sum(case_s), "run_in_worker_s": sum(run_in_s.values()), "run_ins": len(run_in_s),
            "branching_saved_worker_s": saved, "mean_case_s": sum(case_s) / len(case_s) if case_s else math.nan}


def write_outputs(plan: Plan, records: dict[str, dict], out: Path, wall_s: float, workers: int, branch: bool,
                  report: bool) -> dict[str, str]:
    df = table(plan, records)
    df.to_parquet(out / "signatures.parquet", index=False)
    df.to_csv(out / "signatures.csv", index=False)
    run_ins = _read_jsonl(out / "run_ins.jsonl")
    counts = df["status"].value_counts().to_dict()
    summary = {"campaign": plan.spec.name, "spec": str(plan.spec.path), "machine": str(plan.spec.machine),
               "guids": list(plan.guids), "cases": len(plan.cases), "groups": len(plan.groups),
               "ok": int(counts.get("ok", 0)), "failed": int(counts.get("failed", 0)),
               "pending": int(counts.get("pending", 0)), "branch": branch, "workers_last_run": workers,
               "wall_s_last_run": wall_s, "timings": timings(plan, records, run_ins),
               "settings": {k: v for k, v in vars(plan.spec.settings).items()}}
    (out / "campaign.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    files = {"parquet": "signatures.parquet", "csv": "signatures.csv", "summary": "campaign.json"}
    if report:
        from .report import write_report

        write_report(plan, df, out, summary)
        files["report"] = "report.html"
    return files


def _read_jsonl(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out
