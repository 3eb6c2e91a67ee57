"""The paper's experiments (section III) as runnable scenarios: each writes PNG plots, CSV tables
and a summary.json of key figures into its output folder and returns the summary.

    from rotoramb.scenarios import run_scenario
    summary = run_scenario("levitate", machine="examples/test-stand.toml", out="out/levitate", quick=True)

`scripts/scenario <name>` is the command line; docs/scenarios.md describes each scenario.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from .. import fmus
from .common import Context

EXAMPLES = fmus.ROOT / "examples"


def _levitate(ctx: Context, **kw) -> dict:
    from . import levitate
    return levitate.run(ctx, **kw)


def _stability_map(ctx: Context, **kw) -> dict:
    from . import stability_map
    return stability_map.run(ctx, **kw)


def _runup(ctx: Context, **kw) -> dict:
    from . import runup
    return runup.run(ctx, **kw)


def _sensitivity(ctx: Context, **kw) -> dict:
    from . import sensitivity
    return sensitivity.run(ctx, **kw)


def _signatures(ctx: Context, **kw) -> dict:
    from . import signatures
    return signatures.run(ctx, **kw)


def _rsm(which: str):
    def run(ctx: Context, **kw) -> dict:
        from . import rsm
        return getattr(rsm, which)(ctx, **kw)
    return run


SCENARIOS: dict[str, tuple[Callable[..., dict], Path, str]] = {
    "levitate": (_levitate, EXAMPLES / "test-stand.toml",
                 "lift-off from the lower axial stop, AMBs on at t = 0 (Figures 2-3)"),
    "stability-map": (_stability_map, EXAMPLES / "test-stand.toml",
                      "stable region of the radial AMB gains A_pr, B_dif, non-rotating (Figure 4)"),
    "runup": (_runup, EXAMPLES / "test-stand.toml",
              "run-up 0 -> 3600 rpm, max amplitude at the upper AMB per speed (Figure 5)"),
    "rsm-imbalance": (_rsm("run_imbalance"), EXAMPLES / "rsm.toml",
                      "RSM at 3600 rpm: 1x amplitudes at the four AMBs: one-sided, generator imbalance doubled, turned, alone (Table 1)"),
    "rsm-stiffness": (_rsm("run_stiffness"), EXAMPLES / "rsm.toml",
                      "RSM: weakened element 1e8 -> 1e3 N m/rad, 1x amplitudes, spectrum at AMB2 (Table 2, Figure 7)"),
    "rsm-axis-failure": (_rsm("run_axis_failure"), EXAMPLES / "rsm.toml",
                         "RSM: AMB1.y, then all of AMB1, loses its force; spectra, orbits, touchdowns (Figures 8-9)"),
    "sensitivity": (_sensitivity, EXAMPLES / "test-stand.toml",
                    "ISO 14839-3 sensitivity function of every radial axis, standstill and rated speed, peak and zone"),
    "signatures": (_signatures, EXAMPLES / "test-stand.toml",
                   "fault signatures: 1x/2x, subsynchronous content, orbit shape, touchdowns per fault and AMB"),
}


def run_scenario(name: str, machine: str | os.PathLike | None = None, out: str | os.PathLike | None = None,
                 quick: bool = False, progress: bool = True, **options) -> dict:
    """Runs a scenario and returns its summary (also written to <out>/summary.json)."""
    if name not in SCENARIOS:
        raise KeyError(f"no scenario {name!r}; there are {', '.join(SCENARIOS)}")
    func, default_machine, _ = SCENARIOS[name]
    machine = Path(machine) if machine is not None else default_machine
    out = Path(out) if out is not None else fmus.ROOT / "out" / name
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(machine=machine.resolve(), out=out.resolve(), quick=quick, progress=progress)
    return func(ctx, **options)
