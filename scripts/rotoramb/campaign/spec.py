"""The campaign spec (TOML) and its expansion into run-in groups and cases.

A spec names the machine, the operating points (speeds and constant inputs such as a base
acceleration, each a list: their product is the grid), the faults with their targets and
severities, and the signature settings (docs/campaign.md has the format). Every operating point
gets a healthy case. Each fault case's variables are split by the FMUs' model descriptions:

- tunable parameters and inputs are injected at the branch point (after the run-in);
- fixed parameters (e.g. `<b>.<ax>.fault.no_force` and its `t_fail`) can only be set before
  initialisation, so they join the run-in's start values: cases with the same operating point and
  the same fixed values share one run-in (a *group*); most faults need none and share the
  operating point's healthy run-in.

Case and group ids are hashes of everything that determines their result (the FMUs' contents, the
settings, the values), so a resumed or edited campaign reuses exactly the results that still hold.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
from fmpy import read_model_description

from .. import features as feats



class SpecError(ValueError):
    """The spec is malformed; the message says where."""


@dataclass(frozen=True)
class Settings:
    """Signature settings shared by every case."""

    amplifier: str = "averaged"
    run_in: float = 0.7
    """Healthy run-in from t = 0 (s): the branch point."""
    duration: float = 0.8
    """Run after the branch point (s)."""
    settle: float = 0.2
    """Time after the branch point left out of the spectra (s)."""
    step: float | None = None
    """Communication step (s); default: the FMUs' DefaultExperiment step."""
    parameters: Mapping[str, Any] = field(default_factory=dict)
    """Start values for every run."""


@dataclass(frozen=True)
class Spec:
    name: str
    path: Path
    machine: Path
    settings: Settings
    speeds_rpm: tuple[float, ...]
    inputs: Mapping[str, tuple[float, ...]]
    faults: tuple[Mapping[str, Any], ...]


@dataclass(frozen=True)
class Group:
    """One run-in: an operating point with its fixed start values."""

    id: str
    op: str
    start_values: Mapping[str, Any]
    n_run_in: int
    step: float


@dataclass(frozen=True)
class Case:
    """One co-simulation: its group's run-in, then `inject` set at the branch point and
    `n_case` steps, analysed with `settle` (s) after the branch point left out."""

    id: str
    index: int
    group: Group
    op: str
    params: Mapping[str, Any]
    """The table's parameter columns: speed_rpm, the inputs, fault, kind, target, severity."""
    inject: Mapping[str, Any]
    n_case: int
    settle: float
    omega: float

    @property
    def start_values(self) -> Mapping[str, Any]:
        return self.group.start_values


@dataclass(frozen=True)
class Plan:
    spec: Spec
    groups: tuple[Group, ...]
    cases: tuple[Case, ...]
    guids: tuple[str, str]

    def groups_in_use(self, cases) -> list[Group]:
        ids = {c.group.id for c in cases}
        return [g for g in self.groups if g.id in ids]

    def report_case_ids(self) -> list[str]:
        """The cases whose spectra and orbits the report shows: at the first operating point,
        the healthy case and, per fault and target, the most severe one."""
        first = self.cases[0].op
        best: dict[tuple, Case] = {}
        for c in self.cases:
            if c.op != first:
                continue
            key = (c.params["fault"], c.params["target"])
            if key not in best or abs(c.params["severity"]) > abs(best[key].params["severity"]):
                best[key] = c
        return [c.id for c in best.values()]


def load_spec(path: str | os.PathLike) -> Spec:
    path = Path(path).resolve()
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{path}: {e}") from e
    for key in ("name", "machine"):
        if key not in raw:
            raise SpecError(f"{path}: missing `{key}`")
    machine = (path.parent / raw["machine"]).resolve()
    if not machine.is_file():
        raise SpecError(f"{path}: no machine file {machine}")
    speeds, inputs = _operating(path, raw.get("operating", {}))
    settings = _settings(path, raw.get("signature", {}))
    _check_probes(path, settings, speeds)
    return Spec(raw["name"], path, machine, settings, speeds, inputs,
                _faults(path, raw.get("fault", [])))


def _settings(path: Path, sig: Mapping) -> Settings:
    unknown = set(sig) - {"amplifier", "run_in", "duration", "settle", "step", "parameters"}
    if unknown:
        raise SpecError(f"{path}: unknown [signature] keys {sorted(unknown)}")
    settings = Settings(**sig)
    if settings.amplifier not in ("averaged", "switching"):
        raise SpecError(f"{path}: amplifier must be 'averaged' or 'switching', got {settings.amplifier!r}")
    if not 0 <= settings.settle < settings.duration:
        raise SpecError(f"{path}: need 0 <= settle < duration")
    return settings


PROBE_SPEED_MARGIN = 0.05
"""The probes' lines must stay apart over the speed grid widened by this fraction (the diagnosis
matches recordings up to 5% off the grid)."""


def _check_probes(path: Path, settings: Settings, speeds) -> None:
    """The controller's probes (`features.probes_of` of the start values) with lines that can be
    told apart at every speed of the grid widened by PROBE_SPEED_MARGIN, over the analysis window
    (duration - settle), or a SpecError naming the probe settings, the speed and the two lines."""
    try:
        probes = feats.probes_of(settings.parameters)
    except ValueError as e:
        raise SpecError(f"{path}: [signature.parameters]: {e}") from None
    if not probes or not speeds:
        return
    span = settings.duration - settings.settle
    lo, hi = min(speeds) * (1 - PROBE_SPEED_MARGIN), max(speeds) * (1 + PROBE_SPEED_MARGIN)
    # Two lines clash while their spacing is below 2 / span; it changes by at most
    # LINE_SPACING_RATE per Hz of f_rot, so each clash spans at least 4 / (span x rate) Hz of f_rot
    # and a step of a quarter of that lands in every one.
    step_hz = 1.0 / (span * feats.LINE_SPACING_RATE)
    for rpm in np.linspace(lo, hi, max(2, math.ceil((hi - lo) / 60.0 / step_hz) + 1)):
        clash = feats.probe_line_clash(probes, rpm / 60.0, span)
        if clash:
            raise SpecError(f"{path}: [signature.parameters]: the probes ({', '.join(f'{p.axis} at {p.frequency:g} Hz' for p in probes)}) "
                            f"cannot be analysed at {rpm:.0f} rpm over the {span:g} s window: {clash}; choose other frequencies")


def _operating(path: Path, op: Mapping) -> tuple[tuple[float, ...], dict[str, tuple[float, ...]]]:
    speeds = tuple(float(s) for s in _as_list(op.get("speed_rpm", [])))
    if not speeds:
        raise SpecError(f"{path}: [operating] speed_rpm lists no speed")
    return speeds, {k: tuple(float(x) for x in _as_list(v)) for k, v in op.get("inputs", {}).items()}


def _faults(path: Path, faults: list) -> tuple[Mapping[str, Any], ...]:
    for i, fault in enumerate(faults):
        if fault.get("kind") not in FAULT_KINDS:
            raise SpecError(f"{path}: fault {i + 1}: kind must be one of {tuple(FAULT_KINDS)}, got {fault.get('kind')!r}")
    return tuple(faults)


def _as_list(v) -> list:
    return list(v) if isinstance(v, (list, tuple)) else [v]


def fmu_fingerprint(fmu: str | os.PathLike) -> str:
    """A hash of the FMU's files (names and contents, not the archive's dates): it changes with
    the binaries, where the GUID (machine file, model identifier, version) may not."""
    h = hashlib.sha256()
    with zipfile.ZipFile(fmu) as z:
        for name in sorted(z.namelist()):
            h.update(name.encode() + b"\0")
            with z.open(name) as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    h.update(chunk)
    return h.hexdigest()[:16]


def digest(obj: Any) -> str:
    """A short stable hash of a JSON-able value."""
    text = json.dumps(obj, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Variables:
    """The two FMUs' variables: variability and start values, for the split and the defaults."""

    def __init__(self, fmus: tuple[Path, Path]):
        self.md = [read_model_description(str(p)) for p in fmus]
        self.by_fmu = [{v.name: v for v in md.modelVariables} for md in self.md]

    def owners(self, name: str) -> list:
        return [vs[name] for vs in self.by_fmu if name in vs]

    def is_fixed(self, name: str) -> bool:
        """A parameter that no FMU can change after initialisation. A name that is tunable on one
        FMU is injected there only (the controller's Boolean `<ax>.fault.sensor_bias` beside the
        rotor's tunable offset of the same name stays off). An unknown name counts as tunable:
        its case fails, with the FMU's message, where it is set."""
        owners = self.owners(name)
        return bool(owners) and not any(_tunable(v) for v in owners)

    def start(self, name: str) -> float:
        for v in self.owners(name):
            if v.start is not None:
                return float(v.start)
        raise SpecError(f"no FMU has a start value for {name!r}")

    def step(self) -> float:
        steps = [md.defaultExperiment.stepSize for md in self.md if md.defaultExperiment and md.defaultExperiment.stepSize]
        if not steps:
            raise SpecError("no step in the spec and no DefaultExperiment stepSize in the FMUs")
        return min(float(s) for s in steps)


def _tunable(v) -> bool:
    return v.causality == "input" or v.variability == "tunable"


def fault_variants(fault: Mapping[str, Any], vars_: _Variables, t_branch: float) -> list[tuple[dict, dict]]:
    """[(table columns, {variable: value})] for one [[fault]] entry: one per target and severity."""
    kind = fault["kind"]
    targets = _as_list(fault.get("targets", [None]))
    severities = _as_list(fault.get("severity", [FAULT_KINDS[kind].default_severity]))
    out = []
    for target, sev in itertools.product(targets, severities):
        if sev is None:
            raise SpecError(f"fault {kind}: no severity given")
        values = _fault_values(kind, fault, target, sev, vars_, t_branch)
        label = fault.get("name", kind)
        cols = {"fault": label, "kind": kind, "target": target or "", "severity": float(sev)}
        out.append((cols, values))
    return out


@dataclass(frozen=True)
class FaultKind:
    """One fault kind of the spec: the FMU values of one target at one severity
    (`values(fault entry, target, severity, variables, t_branch)`), the severity used when the
    entry gives none (None: the entry must give one), whether severities are factors or offsets
    that scale geometrically (the blind validation draws them log-uniformly), the severity
    that is no fault (the diagnosis does not interpolate across it), and whether the fault is a
    property of the machine before the run (`at_start`: its values join the run-in's start
    values, so the case runs its own run-in instead of branching from the healthy one)."""

    values: Callable[[Mapping, str | None, float, "_Variables", float], dict]
    default_severity: float | None = None
    geometric: bool = False
    neutral: float | None = None
    at_start: bool = False


def _gain_values(fault: Mapping, target: str | None, sev: float, vars_: "_Variables", _t: float) -> dict:
    gain = fault.get("gain", "B_dif")
    names = [f"{_need(target, 'gain_change')}.{ax}.{gain}" for ax in _as_list(fault.get("axes", ["y", "z"]))]
    return {n: float(sev) * vars_.start(n) for n in names}


def _axis_failure_values(fault: Mapping, target: str | None, _sev: float, _v, t_branch: float) -> dict:
    ax = _need(target, "axis_failure")
    return {f"{ax}.fault.no_force": True, f"{ax}.fault.t_fail": t_branch + float(fault.get("delay", 0.0))}


def _set_values(fault: Mapping, _target, sev: float, _v, _t) -> dict:
    variables = _as_list(fault.get("variables", []))
    if not variables:
        raise SpecError("fault set: no `variables`")
    return {n: float(sev) for n in variables}


def _onset(fault: Mapping, t_branch: float) -> float:
    """A fault's onset: the branch point plus the entry's `delay` (default 0)."""
    return t_branch + float(fault.get("delay", 0.0))


def _choice(fault: Mapping, kind: str, key: str, allowed: tuple[str, ...]) -> str:
    value = fault.get(key, allowed[0])
    if value not in allowed:
        raise SpecError(f"fault {kind}: {key} must be {' or '.join(allowed)}, got {value!r}")
    return value


def _coil_lost_values(fault: Mapping, target: str | None, _sev: float, _v, t_branch: float) -> dict:
    ax, side = _need(target, "coil_lost"), _choice(fault, "coil_lost", "side", ("plus", "minus"))
    return {f"{ax}.fault.coil_{side}_lost": True, f"{ax}.fault.t_coil": _onset(fault, t_branch)}


def _current_limit_values(fault: Mapping, target: str | None, sev: float, _v, t_branch: float) -> dict:
    ax = _need(target, "current_limit")
    return {f"{ax}.fault.current_limited": True, f"{ax}.fault.current_limit": float(sev),
            f"{ax}.fault.t_limit": _onset(fault, t_branch)}


def _rub_values(fault: Mapping, target: str | None, sev: float, _v, t_branch: float) -> dict:
    r, direction = _need(target, "rub"), _choice(fault, "rub", "direction", ("y", "z"))
    return {f"{r}.fault.offset_{direction}": float(sev), f"{r}.fault.t_rub": _onset(fault, t_branch)}


def _timed(kind: str, value: str | None, switch: str | None, time: str, seed: str | None = None):
    """A per-axis fault with an onset: the severity sets `<axis>.fault.<value>` (if any), the
    switch `<axis>.fault.<switch>` (if any) is set true, `<axis>.fault.<time>` is the onset, and
    the entry's `seed` (if any) sets `<axis>.fault.<seed>`."""

    def values(fault: Mapping, target: str | None, sev: float, _v, t_branch: float) -> dict:
        ax = _need(target, kind)
        out = {f"{ax}.fault.{time}": _onset(fault, t_branch)}
        if value:
            out[f"{ax}.fault.{value}"] = float(sev)
        if switch:
            out[f"{ax}.fault.{switch}"] = True
        if seed and "seed" in fault:
            out[f"{ax}.fault.{seed}"] = int(fault["seed"])
        return out

    return values


def _sensor_noise_values(fault: Mapping, target: str | None, sev: float, _v, _t: float) -> dict:
    ax = _need(target, "sensor_noise")
    values = {f"{ax}.fault.sensor_noise": float(sev)}
    if "seed" in fault:
        values[f"{ax}.fault.noise_seed"] = int(fault["seed"])
    return values


def _runout_values(fault: Mapping, target: str | None, sev: float, _v, _t: float) -> dict:
    ax = _need(target, "runout")
    order = int(fault.get("harmonic", 1))
    if order not in (1, 2):
        raise SpecError(f"fault runout: harmonic must be 1 or 2, got {order}")
    name = f"{ax}.fault.runout" + ("_2x" if order == 2 else "")
    return {name: float(sev), f"{name}_phase": float(fault.get("phase", 0.0))}


def _crack_values(fault: Mapping, _target, sev: float, _v, t_branch: float) -> dict:
    return {"crack.depth": float(sev), "crack.angle": float(fault.get("angle", 0.0)),
            "crack.switching": bool(fault.get("switching", False)), "crack.t_onset": t_branch}


def _misalignment_values(fault: Mapping, target: str | None, sev: float, _v, t_branch: float) -> dict:
    j = _need(target, "misalignment")
    return {f"{j}.misalignment.angle": float(sev), f"{j}.misalignment.offset": float(fault.get("offset", 0.0)),
            f"{j}.misalignment.runout": float(fault.get("runout", 0.0)), f"{j}.misalignment.t_onset": t_branch}


FAULT_KINDS: dict[str, FaultKind] = {
    "imbalance": FaultKind(lambda f, t, sev, v, tb: {"imbalance.scale": float(sev)}, geometric=True, neutral=1.0),
    "sensor_bias": FaultKind(lambda f, t, sev, v, tb: {f"{_need(t, 'sensor_bias')}.fault.sensor_bias": float(sev)},
                             geometric=True, neutral=0.0),
    "gain_change": FaultKind(_gain_values, neutral=1.0),
    # A weakened element is the rotor's own: set before initialisation, so that the rotor FMU
    # builds its modal basis with it (a stiffness tuned during a run acts only through the
    # nominal basis, which cannot bend at a hinge; the FMU warns).
    "weakened": FaultKind(lambda f, t, sev, v, tb: {f"{_need(t, 'weakened')}.{f.get('stiffness', 'rotational_stiffness')}":
                                                    float(sev)}, geometric=True, at_start=True),
    "axis_failure": FaultKind(_axis_failure_values, default_severity=1.0),
    # The bearing-side faults of the rotor FMU (docs/model.md).
    "coil_lost": FaultKind(_coil_lost_values, default_severity=1.0),
    "supply_drop": FaultKind(_timed("supply_drop", "supply_factor", None, "t_supply"), geometric=True, neutral=1.0),
    "current_limit": FaultKind(_current_limit_values, geometric=True),
    "rub": FaultKind(_rub_values, geometric=True, neutral=0.0),
    # The sensor faults of the rotor FMU and the sampling faults of the controller FMU.
    "sensor_noise": FaultKind(_sensor_noise_values, geometric=True, neutral=0.0),
    "sensor_drift": FaultKind(_timed("sensor_drift", "sensor_drift", None, "t_drift"), geometric=True, neutral=0.0),
    "runout": FaultKind(_runout_values, geometric=True, neutral=0.0),
    "sensor_dead": FaultKind(_timed("sensor_dead", None, "sensor_dead", "t_dead"), default_severity=1.0),
    "lost_samples": FaultKind(_timed("lost_samples", "lost_samples", None, "t_lost", "lost_seed"), geometric=True, neutral=0.0),
    "jitter": FaultKind(_timed("jitter", "jitter", None, "t_jitter", "jitter_seed"), geometric=True, neutral=0.0),
    # The rotor's structural faults.
    "crack": FaultKind(_crack_values, geometric=True, neutral=0.0),
    "misalignment": FaultKind(_misalignment_values, geometric=True, neutral=0.0),
    "set": FaultKind(_set_values),
}
"""The fault kinds of the spec's `[[fault]]` entries (docs/campaign.md); a new kind is one entry."""


def _fault_values(kind: str, fault: Mapping, target: str | None, sev: float, vars_: _Variables, t_branch: float) -> dict:
    return FAULT_KINDS[kind].values(fault, target, sev, vars_, t_branch)


def _need(target: str | None, kind: str) -> str:
    if not target:
        raise SpecError(f"fault {kind}: needs `targets`")
    return target


def whole_steps(seconds: float, h: float, what: str) -> int:
    n = int(round(seconds / h))
    if n < 1 or abs(n * h - seconds) > 1e-9 * max(1.0, seconds):
        raise SpecError(f"{what} = {seconds} s is not a whole number of steps {h} s")
    return n


def expand(spec: Spec, fmus: tuple[Path, Path]) -> Plan:
    """The groups and cases of the spec, in table order: per operating point the healthy case,
    then each fault entry's targets and severities."""
    vars_ = _Variables(fmus)
    s = spec.settings
    h = float(s.step) if s.step else vars_.step()
    n_run_in = whole_steps(s.run_in, h, "run_in")
    n_case = whole_steps(s.duration, h, "duration")
    guids = (vars_.md[0].guid, vars_.md[1].guid)
    base_key = {"models": [fmu_fingerprint(p) for p in fmus], "amplifier": s.amplifier, "step": h,
                "n_run_in": n_run_in, "parameters": dict(s.parameters)}
    variants = _variants(spec, vars_, n_run_in * h)
    groups: dict[str, Group] = {}
    cases: list[Case] = []
    for speed, op_inputs in _operating_points(spec):
        omega = speed * math.pi / 30.0
        op = digest({"speed_rpm": speed, **op_inputs})
        base = {"amplifier.averaged": s.amplifier == "averaged", "spin.prescribed": True,
                "spin.initial_speed": omega, "drive.speed": omega, **dict(s.parameters), **op_inputs}
        for cols, values in variants:
            at_start = cols["kind"] in FAULT_KINDS and FAULT_KINDS[cols["kind"]].at_start
            fixed = {k: v for k, v in values.items() if at_start or vars_.is_fixed(k)}
            inject = {k: v for k, v in values.items() if k not in fixed}
            start = {**base, **fixed}
            gid = digest({**base_key, "start": start})
            group = groups.setdefault(gid, Group(gid, op, start, n_run_in, h))
            cid = digest({"group": gid, "inject": inject, "n_case": n_case, "settle": s.settle})
            params = {"speed_rpm": speed, **op_inputs, **cols}
            cases.append(Case(cid, len(cases), group, op, params, inject, n_case, float(s.settle), omega))
    _check_unique(spec, cases)
    return Plan(spec, tuple(groups.values()), tuple(cases), guids)


def _variants(spec: Spec, vars_: _Variables, t_branch: float) -> list[tuple[dict, dict]]:
    """(table columns, values) of the healthy case and of every fault variant."""
    out = [({"fault": "healthy", "kind": "healthy", "target": "", "severity": 0.0}, {})]
    for fault in spec.faults:
        out += fault_variants(fault, vars_, t_branch)
    return out


def _operating_points(spec: Spec):
    """(speed in rpm, {input: level}) over the grid, speeds outermost."""
    names = list(spec.inputs)
    for speed, *levels in itertools.product(spec.speeds_rpm, *(spec.inputs[n] for n in names)):
        yield speed, dict(zip(names, levels))


def _check_unique(spec: Spec, cases: list[Case]) -> None:
    ids = [c.id for c in cases]
    if len(set(ids)) != len(ids):
        dup = sorted({c.params["fault"] for c in cases if ids.count(c.id) > 1})
        raise SpecError(f"{spec.path}: the spec lists the same case twice ({', '.join(dup)})")
