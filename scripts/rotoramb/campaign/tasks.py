"""What a worker runs: a group's run-in (its serialized FMU states), a case from that state, and
the same case from t = 0 without branching. The signature columns are those of
`rotoramb.scenarios.signatures.analyse`, one set per radial AMB, prefixed `<amb>.`, and the
measurable features of `rotoramb.features` (`<b>.<ax>.<feature>`, `<b>.<feature>`) of the case's
recording: the channels an AMB machine records (`rotoramb.recording`) over the steady window.

A case's run, branched or not, is: the group's start values, initialisation at t = 0, n_run_in
healthy steps (or the deserialized state at that point), the fault's tunable values set at the
branch point, n_case steps recorded from the branch point on.
"""

from __future__ import annotations

import hashlib
import math
import os
import signal
import tempfile
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .. import features as feats
from ..cosim import CosimResult
from ..recording import recorded_channels
from ..scenarios.common import Machine
from ..scenarios.signatures import analyse, steady_window
from .pair import Pair, PairState
from .spec import Case, Group

SPECTRUM_ORDERS = 5.0
"""The report's spectra go up to this multiple of the rotation frequency."""
ORBIT_POINTS = 400

_MACHINES: dict[str, Machine] = {}


def machine_from_text(text: str) -> Machine:
    """The machine parsed from its file's text (cached per process; workers need not see the file)."""
    key = hashlib.sha256(text.encode()).hexdigest()
    m = _MACHINES.get(key)
    if m is None:
        with tempfile.TemporaryDirectory(prefix="rotoramb-machine-") as folder:
            path = os.path.join(folder, "machine.toml")
            with open(path, "w") as f:
                f.write(text)
            m = _MACHINES[key] = Machine(path)
    return m


def signals(m: Machine) -> list[str]:
    """What a case records: the spin angle, displacement and control current of every radial
    axis, the retainers' touchdown counts."""
    per_axis = [f"{b.name}.{ax}.{s}" for b in m.radial for ax in ("y", "z") for s in ("displacement", "I_star")]
    ours = ["spin.angle", *per_axis, *(f"{r}.touchdowns" for r in m.retainers)]
    return ours + [c for c in recorded_channels(m) if c not in ours]


@dataclass(frozen=True)
class RunIn:
    """A group's run-in: the FMU states at the branch point and what computing them took."""

    state: PairState
    elapsed_s: float
    setup_s: float
    worker: str


def run_in(group: Group, fmus: Sequence) -> RunIn:
    """The group's run-in from t = 0."""
    t0 = time.perf_counter()
    with Pair(fmus, group.step) as pair:
        t1 = time.perf_counter()
        _guarded(pair, lambda: _initialize_and_run_in(pair, group))
        state = pair.serialize()
    return RunIn(state, **_times(t0, t1))


def run_case(case: Case, start: RunIn, fmus: Sequence, machine_text: str, keep_trace: bool = False,
             die_once: str | None = None, keep_recording: bool = False) -> dict:
    """The case branched from its group's saved state. `die_once` (a testing aid, a marker file's
    path): unless the marker exists, write it and SIGKILL this process once the state is restored."""
    t0 = time.perf_counter()
    state = start.state
    m = machine_from_text(machine_text)
    with Pair(fmus, case.group.step) as pair:
        t1 = time.perf_counter()
        _guarded(pair, lambda: pair.restore(state))
        if die_once is not None:
            _die_once(die_once, case)
        out = _guarded(pair, lambda: _fault_run(pair, case, m, keep_trace, keep_recording))
    out.update(_times(t0, t1))
    return out


def run_case_from_start(case: Case, fmus: Sequence, machine_text: str, keep_trace: bool = False,
                        keep_recording: bool = False) -> dict:
    """The case without branching: its own run-in from t = 0, then the fault."""
    t0 = time.perf_counter()
    m = machine_from_text(machine_text)
    with Pair(fmus, case.group.step) as pair:
        t1 = time.perf_counter()
        _guarded(pair, lambda: _initialize_and_run_in(pair, case.group))
        out = _guarded(pair, lambda: _fault_run(pair, case, m, keep_trace, keep_recording))
    out.update(_times(t0, t1))
    return out


def _initialize_and_run_in(pair: Pair, group: Group) -> None:
    pair.initialize(group.start_values)
    pair.advance(group.n_run_in)


def _fault_run(pair: Pair, case: Case, m: Machine, keep_trace: bool, keep_recording: bool) -> dict:
    pair.inject(case.inject)
    rec = pair.recorder(signals(m), case.n_case + 1)
    pair.advance(case.n_case, rec)
    res = CosimResult(time=rec.time[:rec.row].copy(), values=rec.values())
    rows, window = analyse(res, m, case.omega, case.settle)
    time, channels = recording(res, m, case.omega, case.settle)
    measured, _ = feats.extract(time, channels, feats.nearest_retainers(m), feats.probes_of(case.group.start_values))
    measured.pop("speed_rpm")
    out: dict[str, Any] = {"signature": {**flatten(rows), **measured}, "window": window}
    if keep_trace:
        out["trace"] = trace(res, m, case.omega, case.settle)
    if keep_recording:
        out["recording"] = {"time": time, **channels}
    return out


def recording(res: CosimResult, m: Machine, omega: float, settle: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The case's recording: the channels an AMB machine records (`recorded_channels`) over the
    steady window of `analyse` (whole revolutions after `settle`)."""
    i0, i1, _, _ = steady_window(res.time, omega, settle)
    return res.time[i0:i1].copy(), {c: res[c][i0:i1].copy() for c in recorded_channels(m)}


def flatten(rows: list[dict]) -> dict:
    """One row per AMB -> one dict with `<amb>.<column>` keys."""
    out = {}
    for row in rows:
        amb = row["amb"]
        for k, v in row.items():
            if k != "amb":
                out[f"{amb}.{k}"] = v
    return out


def trace(res: CosimResult, m: Machine, omega: float, settle: float) -> dict[str, np.ndarray]:
    """For the report: per radial AMB and axis the displacement amplitude spectrum over the
    steady window (up to SPECTRUM_ORDERS x), and the orbit (y, z) of its last revolutions."""
    t = res.time
    i0, i1, n_rev, _ = steady_window(t, omega, settle)
    h = float(t[1] - t[0])
    n = i1 - i0
    f = np.fft.rfftfreq(n, d=h)
    keep = f <= SPECTRUM_ORDERS * omega / (2 * math.pi)
    out = {"frequency_hz": f[keep]}
    per_rev = 2 * math.pi / omega / h
    j0 = max(i0, i1 - int(math.ceil(min(n_rev, 3) * per_rev)))
    stride = max(1, (i1 - j0) // ORBIT_POINTS)
    for b in m.radial:
        for ax in ("y", "z"):
            x = res[f"{b.name}.{ax}.displacement"]
            X = np.fft.rfft(x[i0:i1]) / n
            X[1:] *= 2.0
            out[f"{b.name}.{ax}.spectrum"] = np.abs(X[keep])
            out[f"{b.name}.{ax}.orbit"] = x[j0:i1:stride]
    return out


def _times(t0: float, t1: float) -> dict:
    """setup_s: unpacking and loading the FMUs (t0 to t1); elapsed_s: the co-simulation and
    its analysis (t1 to now); the worker's address."""
    return {"setup_s": t1 - t0, "elapsed_s": time.perf_counter() - t1, "worker": _worker()}


def _guarded(pair: Pair, action):
    """Runs `action`; an exception carries the FMUs' last log messages."""
    try:
        return action()
    except Exception as e:
        log = pair.messages()
        if log:
            raise RuntimeError(f"{type(e).__name__}: {e}; FMU log: " + " | ".join(log[-5:])) from None
        raise


def _die_once(marker: str, case: Case) -> None:
    """Writes the marker (worker address, pid, case id) and SIGKILLs this process, unless the
    marker exists: the task's second run goes through."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return
    os.write(fd, f"worker={_worker()} pid={os.getpid()} case={case.id}\n".encode())
    os.fsync(fd)
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


def _worker() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"
