"""The profile rows of scripts/bench: instruction counts (valgrind --tool=callgrind, repeatable under
load, unlike times) of the communication steps of tests/benches/fmu_suite.rs's cases (every case
of out/bench/cases.txt), with
collection toggled on inside the FMI calls only (fmi2DoStep, fmi2GetReal, fmi2SetReal: neither
instantiation nor initialization is counted), split into the rotor model's doStep, the
controller's, the get/set of the exchange and the rest (the FMI wrappers), and the functions
that dominate (exclusive cost, summed over inlined source files). Prints one line per case:

    profile case=<c> steps=<n> ir_per_step=<n> exchange=<n> do_steps=<n> top=<fn>:<pct>;...

and writes the 25 costliest functions to out/bench/profile-<case>.txt.

    .venv/bin/python scripts/rotoramb/bench_profile.py <fmu_suite binary> [case ...]
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "out" / "bench"
STEPS = {"overhead": 2000, "linear": 10000, "fmu": 1000, "scaling": 1000}
"""Communication steps profiled per case group (the linear case always runs its 1 s, 10 000 steps)."""
LINE = re.compile(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+(?:=> )?([^:]*):(.*?)(?: \[[^\]]*\])?(?: \(\d+x\))?$")
EXCHANGE = "fmu_suite::Pair::exchange"
DO_STEP = "fmi_sys::fmi2::Fmi2Binding::fmi2DoStep"
"""The master's fmi2DoStep binding: its inclusive cost holds both FMUs' doSteps (the FMU libraries
are built with whole-program optimization, which inlines each model's doStep into its fmi2DoStep
and splits that over the source files, so the two are not told apart here; the overhead rows time
the controller's doStep alone)."""


def costs(output: str, combine=sum) -> dict[str, int]:
    """Cost per function name from callgrind_annotate's function list, combined over the source
    files its code is attributed to (inlining splits a function by file): summed for exclusive
    costs; for inclusive ones, where each entry holds the whole call, the largest."""
    per = defaultdict(list)
    listing = output.split("file:function", 1)[-1]
    for line in listing.splitlines():
        m = LINE.match(line)
        if m:
            per[m.group(3).strip()].append(int(m.group(1).replace(",", "")))
    return {f: combine(c) for f, c in per.items()}


def annotate(path: Path, inclusive: bool) -> str:
    args = ["callgrind_annotate", "--auto=no", f"--inclusive={'yes' if inclusive else 'no'}", "--threshold=100", str(path)]
    return subprocess.run(args, capture_output=True, text=True, check=True).stdout


def profile(binary: str, case: str, steps: int) -> str:
    data = OUT / f"callgrind-{case}.out"
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={data}", "--toggle-collect=fmi2DoStep",
           "--toggle-collect=fmi2GetReal", "--toggle-collect=fmi2SetReal", binary, "--steps", case, str(steps)]
    subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT)
    exclusive = costs(annotate(data, False))
    total = sum(exclusive.values())
    inclusive = costs(annotate(data, True), max)
    parts = {"exchange": inclusive.get(EXCHANGE, 0), "do_steps": inclusive.get(DO_STEP, 0)}
    top = sorted(exclusive.items(), key=lambda kv: -kv[1])
    (OUT / f"profile-{case}.txt").write_text(
        f"callgrind, {steps} communication steps of {case}, collected inside fmi2DoStep/GetReal/SetReal: {total} instructions\n"
        + "".join(f"{c:>14,} {100 * c / total:5.1f}%  {f}\n" for f, c in top[:25]))
    shown = ";".join(f"{short(f)}:{100 * c / total:.1f}" for f, c in top[:5])
    fields = " ".join(f"{k}={v / steps:.0f}" for k, v in parts.items())
    return f"profile case={case} steps={steps} ir_per_step={total / steps:.0f} {fields} top={shown}"


def short(function: str) -> str:
    """A function name without its generic arguments and crate path, for the table."""
    name = re.sub(r"<[^<>]*>", "", re.sub(r"<[^<>]*>", "", function))
    return "::".join(name.split("::")[-2:]).replace(" ", "")


def main(argv: list[str]) -> None:
    binary, *wanted = argv
    for line in (OUT / "cases.txt").read_text().splitlines():
        case = dict(f.split("=", 1) for f in line.split())
        if not wanted or any(w == "profile" or w in case["case"] for w in wanted):
            print(profile(binary, case["case"], STEPS[case["group"]]), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
