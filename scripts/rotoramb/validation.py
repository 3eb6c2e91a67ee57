"""Blind validation of the diagnosis (docs/diagnosis.md): a database campaign per machine, then a
test set the database never saw, diagnosed case by case.

Each test case is drawn with its own random generator (seeded from the test seed, not the
database's): a machine variant the database does not model, written as its own machine file and
exported (`perturbed_machine`):

- the imbalance distribution: every `[[imbalance]]` range split into `IMBALANCE_SEGMENTS` equal
  parts, each with its eccentricity (e1, e2) scaled by U(1 - IMBALANCE_SCALE, 1 + IMBALANCE_SCALE)
  and turned by U(-IMBALANCE_TURN, IMBALANCE_TURN); every disk eccentricity likewise (the rotor
  FMU has only the tunable `imbalance.scale`, so the distribution is the machine file's);
- parameter scatter: each radial bearing's support stiffness c_n x U(0.9, 1.1), magnet L0 x
  U(0.95, 1.05), its sensor's T1 x U(0.8, 1.2) (fixed at export, not FMU start values);

then an operating point (a database speed x U(0.98, 1.02), a database load level), a fault
(healthy with probability `HEALTHY_SHARE`, else one of the database's fault entries, a target
and a severity drawn by `draw_severity`: between the entry's levels on one side of the kind's
neutral value, log-uniform for the kinds whose severities scale geometrically; a random fault's
seed drawn too, so that its stream is not the database's), its run from t = 0 (no branching, the
variant's own run-in) with white sensor noise of `NOISE_RMS` on every radial axis through the
rotor FMU's own `<b>.<ax>.fault.sensor_noise` from t = 0, each axis with its own
`fault.noise_seed` drawn from the case's generator (so the controller acts on the noisy signal
and the noise reaches I* through the loop), its recording, and the diagnosis against the
database. A case whose run fails (the rotor reaching the magnets: a trip, no steady recording)
is kept as such and left out of the rates.

A case counts as right when the best hypothesis has the true fault label and target (a healthy
case: healthy), and a hypothesis fits; its severity is right when the best hypothesis's level is
within one database level of the level nearest the true severity.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import fmus as fmu_build
from .campaign import tasks
from .campaign.pair import discard
from .campaign.spec import FAULT_KINDS, Spec, expand, load_spec
from .scenarios.common import quantity

IMBALANCE_SEGMENTS = 3
IMBALANCE_SCALE = 0.1
IMBALANCE_TURN = 15.0  # deg
SCATTER = {"support_stiffness": 0.10, "L0": 0.05, "T1": 0.20}
SPEED_OFF = 0.02
NOISE_RMS = 0.5e-6  # m
HEALTHY_SHARE = 0.25
SEEDED_KINDS = ("sensor_noise", "lost_samples", "jitter")
"""The kinds whose entry's `seed` sets a random stream: a blind case draws its own."""
SEED_RANGE = (1, 2 ** 31 - 1)


@dataclass(frozen=True)
class TestCase:
    index: int
    spec: Path
    seed: int


def toml_dumps(doc: dict) -> str:
    """A machine file's dict as TOML: top-level values, tables, arrays of tables, inline tables for
    the dicts inside them."""
    lines = []
    tables, arrays = {}, {}
    for k, v in doc.items():
        if isinstance(v, dict):
            tables[k] = v
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays[k] = v
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in tables.items():
        _table(lines, [k], v)
    for k, items in arrays.items():
        for item in items:
            lines.append(f"\n[[{_key(k)}]]")
            lines += [f"{_key(a)} = {_value(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"


def _table(lines: list, path: list[str], table: dict) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    subs = {k: v for k, v in table.items() if isinstance(v, dict)}
    if scalars or not subs:
        lines.append(f"\n[{'.'.join(_key(p) for p in path)}]")
        lines += [f"{_key(a)} = {_value(b)}" for a, b in scalars.items()]
    for k, v in subs.items():
        _table(lines, path + [k], v)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(a)} = {_value(b)}" for a, b in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def perturbed_machine(raw: dict, rng: np.random.Generator) -> dict:
    """The machine file's dict with a new imbalance distribution and the parameter scatter."""
    doc = json.loads(json.dumps(raw))
    doc["name"] = raw["name"]
    for b in doc.get("radial_amb", []):
        b["support_stiffness"] = quantity(b["support_stiffness"]) * _factor(rng, SCATTER["support_stiffness"])
        b["magnet"]["L0"] = quantity(b["magnet"]["L0"]) * _factor(rng, SCATTER["L0"])
    for s in doc.get("sensor", []):
        if "T1" in s:
            s["T1"] = quantity(s["T1"]) * _factor(rng, SCATTER["T1"])
    for d in doc.get("disk", []):
        if "eccentricity" in d:
            e, ph = _turned(rng, quantity(d["eccentricity"]), math.degrees(quantity(d.get("eccentricity_phase", 0.0))))
            d["eccentricity"], d["eccentricity_phase"] = e, f"{ph} deg"
    parts = []
    for imb in doc.get("imbalance", []):
        x0, x1 = quantity(imb["from"]), quantity(imb["to"])
        e1, e2 = quantity(imb.get("e1", 0.0)), quantity(imb.get("e2", 0.0))
        edges = np.linspace(x0, x1, IMBALANCE_SEGMENTS + 1)
        for i in range(IMBALANCE_SEGMENTS):
            mag, ph = _turned(rng, math.hypot(e1, e2), math.degrees(math.atan2(e2, e1)))
            part = {k: v for k, v in imb.items() if k not in ("from", "to", "e1", "e2", "name")}
            parts.append({"name": f"{imb.get('name', 'imbalance')}-{i + 1}", "from": float(edges[i]), "to": float(edges[i + 1]),
                          "e1": mag * math.cos(math.radians(ph)), "e2": mag * math.sin(math.radians(ph)), **part})
    if parts:
        doc["imbalance"] = parts
    return doc


def _factor(rng, rel: float) -> float:
    return float(1.0 + rng.uniform(-rel, rel))


def _turned(rng, magnitude: float, phase_deg: float) -> tuple[float, float]:
    return magnitude * _factor(rng, IMBALANCE_SCALE), phase_deg + float(rng.uniform(-IMBALANCE_TURN, IMBALANCE_TURN))


def draw_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(*SEED_RANGE))


def noise_parameters(raw_machine: dict, rng: np.random.Generator) -> dict:
    """The rotor FMU's sensor noise of `NOISE_RMS` on every radial axis, from t = 0, each axis with
    its own seed."""
    out = {}
    for b in raw_machine.get("radial_amb", []):
        for ax in ("y", "z"):
            out[f"{b['name']}.{ax}.fault.sensor_noise"] = NOISE_RMS
            out[f"{b['name']}.{ax}.fault.noise_seed"] = draw_seed(rng)
    return out


def draw_case(spec: Spec, rng: np.random.Generator, healthy_share: float = HEALTHY_SHARE) -> tuple[float, dict, dict | None]:
    """(speed in rpm, {input: level}, the [[fault]] entry with one target, one severity and, for
    a random fault, its own seed; or None for healthy)."""
    speed = float(rng.choice(spec.speeds_rpm)) * (1.0 + float(rng.uniform(-SPEED_OFF, SPEED_OFF)))
    inputs = {k: float(rng.choice(v)) for k, v in spec.inputs.items()}
    if rng.uniform() < healthy_share or not spec.faults:
        return speed, inputs, None
    entry = dict(spec.faults[int(rng.integers(len(spec.faults)))])
    targets = entry.get("targets")
    if targets:
        entry["targets"] = [targets[int(rng.integers(len(targets)))]]
    levels = sorted(float(s) for s in entry.get("severity", []))
    if levels:
        entry["severity"] = [draw_severity(levels, FAULT_KINDS[entry["kind"]], rng)]
    if entry["kind"] in SEEDED_KINDS:
        entry["seed"] = draw_seed(rng)
    return speed, inputs, entry


def draw_severity(levels: list[float], kind, rng: np.random.Generator) -> float:
    """A severity between the levels on one side of the kind's neutral value (no fault), the side
    drawn first: between the side's smallest and largest level, or, with one level on the side,
    within a quarter of its distance to the neutral value around it; log-uniform for geometric
    kinds, else uniform."""
    n = kind.neutral
    sides = [levels] if n is None else [s for s in ([v for v in levels if v < n], [v for v in levels if v > n]) if s]
    side = sides[int(rng.integers(len(sides)))]
    geometric = kind.geometric and side[0] > 0
    f = (math.log if geometric else float)
    lo, hi = f(side[0]), f(side[-1])
    if len(side) == 1 and n is not None and (not geometric or n > 0):
        half = abs(lo - f(n)) / 4
        lo, hi = lo - half, lo + half
    x = float(rng.uniform(lo, hi))
    return math.exp(x) if geometric else x


def run_test_case(db_spec: str, index: int, seed: int, out: str, healthy_share: float = HEALTHY_SHARE) -> dict:
    """One blind case: the variant machine, its FMUs, the drawn case run from t = 0 with the
    sensor noise through the rotor FMU, its recording written to `out`/recordings/<index>.parquet
    and its truth beside it (<index>.json, with `status` "ok", or "failed" and the error when the
    run failed). Returns the truth and timings; a case whose truth exists is not run again."""
    from .recording import write_recording

    path = Path(out) / "recordings" / f"{index:04d}.parquet"
    truth_file = path.with_suffix(".json")
    if truth_file.is_file() and (path.is_file() or json.loads(truth_file.read_text()).get("status") == "failed"):
        return json.loads(truth_file.read_text())
    t0 = time.perf_counter()
    spec = load_spec(db_spec)
    rng = np.random.default_rng([seed, index])
    raw = tomllib.loads(spec.machine.read_text())
    variant = perturbed_machine(raw, rng)
    speed, inputs, entry = draw_case(spec, rng, healthy_share)
    noise = noise_parameters(raw, np.random.default_rng([seed, index, 1]))
    settings = replace(spec.settings, parameters={**dict(spec.settings.parameters), **noise})
    with tempfile.TemporaryDirectory(prefix="rotoramb-blind-") as tmp:
        machine = Path(tmp) / "machine.toml"
        machine.write_text(toml_dumps(variant))
        fm = fmu_build.export_fmus(machine, out_dir=Path(tmp) / "fmus")
        one = replace(spec, machine=machine, settings=settings, speeds_rpm=(speed,),
                      inputs={k: (v,) for k, v in inputs.items()}, faults=(entry,) if entry else ())
        case = expand(one, (fm.rotor, fm.amb)).cases[-1]
        try:
            res = tasks.run_case_from_start(case, (fm.rotor, fm.amb), machine.read_text(), keep_recording=True)
        except Exception as e:  # noqa: BLE001 - a failed run is the case's outcome
            res = {"error": f"{type(e).__name__}: {e}"}
        discard((fm.rotor, fm.amb))  # this case's own FMUs: no other case uses them
    p = case.params
    truth = {"index": index, "machine": spec.name, "recording": str(path), "fault": p["fault"], "kind": p["kind"],
             "target": p["target"], "severity": p["severity"], "speed_rpm": speed, **{f"load:{k}": v for k, v in inputs.items()},
             "status": "failed" if "error" in res else "ok", "seconds": time.perf_counter() - t0}
    if "error" in res:
        truth["error"] = res["error"][:2000]
    else:
        rec = res["recording"]
        time_ = rec.pop("time")
        path.parent.mkdir(parents=True, exist_ok=True)
        write_recording(path, time_, rec)
    truth_file.parent.mkdir(parents=True, exist_ok=True)
    truth_file.write_text(json.dumps(truth) + "\n")
    return truth


def run_test_set(db_spec: Path, n: int, seed: int, out: Path, workers: int, healthy_share: float = HEALTHY_SHARE) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_test_case, str(db_spec), i, seed, str(out), healthy_share) for i in range(n)]
        return [f.result() for f in futures]


def score(truth: dict, d, levels: dict) -> dict:
    """Right kind and location, right severity (within one level), the verdict."""
    best = d.hypotheses[0] if d.fits else None
    kind_ok = best is not None and best["fault"] == truth["fault"] and (best["target"] or "") == (truth["target"] or "")
    sev_ok = None
    lv = levels.get((truth["fault"], truth["target"]))
    if truth["kind"] not in ("healthy", "axis_failure") and lv and len(lv) > 1:
        true_i = int(np.argmin(np.abs(np.log(np.array(lv)) - math.log(truth["severity"])))) if min(lv) > 0 else \
            int(np.argmin(np.abs(np.array(lv) - truth["severity"])))
        sev_ok = bool(kind_ok and abs(lv.index(best["level"]) - true_i) <= 1)
    return {"called_fault": best["fault"] if best else "no fit", "called_target": best["target"] if best else "",
            "called_severity": best["severity"] if best else math.nan, "score": best["score"] if best else math.nan,
            "chi2": d.closest["chi2"], "threshold": d.chi2_threshold, "kind_location_ok": kind_ok, "severity_ok": sev_ok}


def summarize(rows: list[dict]) -> dict:
    faults = [r for r in rows if r["kind"] != "healthy"]
    healthy = [r for r in rows if r["kind"] == "healthy"]
    sev = [r for r in rows if r["severity_ok"] is not None]
    ok = [r for r in rows if r["kind_location_ok"]]
    return {"cases": len(rows), "fault_cases": len(faults), "healthy_cases": len(healthy),
            "kind_location_right": _share(faults, "kind_location_ok"), "severity_within_one_level": _share(sev, "severity_ok"),
            "healthy_called_healthy": _share(healthy, "kind_location_ok"), "all_right": len(ok) / len(rows) if rows else math.nan,
            "mean_top_score_of_fitting": float(np.mean([r["score"] for r in rows if np.isfinite(r["score"])])) if rows else math.nan,
            "no_fit": sum(1 for r in rows if r["called_fault"] == "no fit")}


def _journal_rate(journal: Path) -> tuple[int, float]:
    """(cases, compute seconds) of the campaign run that recorded the most cases: the journal's
    lines carry the seconds since that run's first submission (`finished_after_s`), which restart
    at each run."""
    runs, last = [], math.inf
    for line in journal.read_text().splitlines():
        try:
            t = float(json.loads(line).get("finished_after_s", math.nan))
        except (json.JSONDecodeError, TypeError, ValueError):
            continue
        if not t >= last:
            runs.append([0, 0.0])
        runs[-1][0] += 1
        runs[-1][1] = max(runs[-1][1], t)
        last = t
    return tuple(max(runs, key=lambda r: r[0])) if runs else (0, 0.0)


def _share(rows: list[dict], key: str) -> float:
    return sum(1 for r in rows if r[key]) / len(rows) if rows else math.nan


def confusion(rows: list[dict]) -> tuple[list[str], list[str], np.ndarray]:
    """Counts of true fault label (rows) x called fault label (columns, with "no fit")."""
    true = sorted({r["fault"] for r in rows}, key=lambda f: (f != "healthy", f))
    called = true + sorted({r["called_fault"] for r in rows} - set(true) - {"no fit"}) + ["no fit"]
    m = np.zeros((len(true), len(called)), int)
    for r in rows:
        m[true.index(r["fault"]), called.index(r["called_fault"])] += 1
    return true, called, m


def confusion_markdown(true: list[str], called: list[str], m: np.ndarray) -> str:
    head = "| true \\ called | " + " | ".join(called) + " |"
    sep = "|---|" + "---|" * len(called)
    body = ["| " + t + " | " + " | ".join(str(x) if x else "." for x in row) + " |" for t, row in zip(true, m)]
    return "\n".join([head, sep, *body])


def confusion_png(path: Path, true: list[str], called: list[str], m: np.ndarray, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1.2 + 1.0 * len(called), 1.0 + 0.6 * len(true)), dpi=100)
    ax.imshow(m / np.maximum(m.sum(axis=1, keepdims=True), 1), cmap="Blues", vmin=0, vmax=1)
    for i in range(len(true)):
        for j in range(len(called)):
            if m[i, j]:
                ax.text(j, i, str(m[i, j]), ha="center", va="center", fontsize=9)
    ax.set_xticks(range(len(called)), called, rotation=35, ha="right", fontsize=8)
    ax.set_yticks(range(len(true)), true, fontsize=8)
    ax.set_xlabel("called")
    ax.set_ylabel("true")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    from .plots import save

    return save(fig, path)


def validate_blind(db_specs: list[Path], n_per_spec: list[int], seed: int, out: Path, workers: int,
                   progress: bool = True) -> dict:
    """Runs each database campaign (resumable, in `out`/db/<name>; its table, not its HTML report,
    which `scripts/campaign` draws), the blind test set of each, the diagnoses; writes
    results.csv, validation.json, confusion.png and confusion.md into `out`."""
    import pandas as pd

    from .campaign import Options, run_campaign
    from .diagnosis import Database, diagnose_recording
    from .recording import read_recording

    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"seed": seed, "databases": {}, "test": {}}
    rows: list[dict] = []
    for spec_path, n in zip(db_specs, n_per_spec):
        spec = load_spec(spec_path)
        db_out = out / "db" / spec.name
        t0 = time.perf_counter()
        outcome = run_campaign(spec_path, db_out, Options(workers=workers, progress=progress, report=False))
        info = json.loads((db_out / "campaign.json").read_text())
        ran, compute_s = (outcome.ran, outcome.compute_s) if outcome.ran else _journal_rate(db_out / "journal.jsonl")
        summary["databases"][spec.name] = {
            "cases": outcome.total, "ok": outcome.ok, "failed": outcome.failed, "ran_now": outcome.ran,
            "rate_cases": ran, "compute_s": compute_s, "cases_per_minute": 60 * ran / compute_s if compute_s else None,
            "wall_s": time.perf_counter() - t0, "branching_saved_worker_s": info["timings"]["branching_saved_worker_s"],
            "case_worker_s": info["timings"]["case_worker_s"], "run_in_worker_s": info["timings"]["run_in_worker_s"]}
        db = Database.load(db_out)
        t1 = time.perf_counter()
        truths = run_test_set(spec_path, n, seed, out / "test" / spec.name / f"seed-{seed}", workers)
        mean_s = float(np.mean([t["seconds"] for t in truths])) if truths else math.nan
        failed = [t for t in truths if t.get("status", "ok") != "ok"]
        summary["test"][spec.name] = {"cases": n, "wall_s_now": time.perf_counter() - t1, "mean_case_s": mean_s,
                                      "cases_per_minute": 60 * workers / mean_s, "failed_runs": len(failed),
                                      "failed": [{k: t[k] for k in ("index", "fault", "target", "severity", "error")} for t in failed]}
        for truth in truths:
            if truth in failed:
                continue
            d, _ = diagnose_recording(read_recording(truth["recording"]), db)
            rows.append({**truth, **score(truth, d, db.levels)})
    pd.DataFrame(rows).to_csv(out / "results.csv", index=False)
    summary["result"] = summarize(rows)
    summary["per_machine"] = {name: summarize([r for r in rows if r["machine"] == name]) for name in summary["test"]}
    true, called, m = confusion(rows)
    summary["confusion"] = {"true": true, "called": called, "counts": m.tolist()}
    (out / "confusion.md").write_text(confusion_markdown(true, called, m) + "\n")
    confusion_png(out / "confusion.png", true, called, m, f"blind test: {len(rows)} cases (seed {seed})")
    (out / "validation.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary
