"""Signature campaigns (rotoramb.campaign, scripts/campaign), each checked against a result that
does not come from the campaign machinery:

- a small campaign on a LocalCluster of 2 single-threaded worker processes, branched from saved
  FMU states, equals bit for bit the same cases run one by one in this process from t = 0 through
  the same run-in (no Dask, no saved state);
- a case with an invalid value (a sensor bias of 2 m, outside the FMU's range of +-1 m) is
  recorded as failed with the FMU's message and the others finish;
- killed (SIGKILL of the whole process group), then losing a worker process mid-case and
  interrupted (SIGINT to the process group, as Ctrl-C) while it waits in a known state (two more
  cases recorded, the lost case run again by another worker), the campaign resumes without
  redoing finished cases or run-ins and ends with the same table as the uninterrupted run;
- the HTML report, rendered by headless Chromium, has every image decoded (a script in the page
  checks naturalWidth) and the screenshot shows the figures' line colours;
- the large example spec expands to the number of cases and run-in groups its lists give;
- the bearing-side fault kinds expand to the rotor FMU's tunable fault parameters, branched from
  one healthy run-in, each branched case equal bit for bit to the same case run from t = 0.
"""

import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, exported
from rotoramb.campaign import Options, expand, load_spec, run_campaign
from rotoramb.campaign import tasks
from rotoramb.campaign.report import FAULT_COLOUR, HEALTHY_COLOUR
from rotoramb.campaign.spec import Plan, SpecError
from rotoramb.campaign.store import Journal

SMALL = ROOT / "examples" / "campaigns" / "test-stand-small.toml"
LARGE = ROOT / "examples" / "campaigns" / "test-stand-210.toml"
CAMPAIGN = ROOT / "scripts" / "campaign"
INVALID = """
[[fault]]
name = "invalid bias"
kind = "set"
variables = ["upper.z.fault.sensor_bias"]
severity = [2.0]     # m: outside the rotor FMU's range [-1, 1] m
"""
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def small_spec(folder: Path) -> Path:
    """The small example spec with the machine as an absolute path, plus the invalid case."""
    text = SMALL.read_text().replace('"../test-stand.toml"', f'"{ROOT / "examples" / "test-stand.toml"}"')
    path = folder / "small.toml"
    path.write_text(text + INVALID)
    return path


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """The small campaign run once, uninterrupted, on LocalCluster(n_workers=2, threads_per_worker=1,
    processes=True): (spec path, outcome, table, plan)."""
    exported("test-stand")
    folder = tmp_path_factory.mktemp("campaign")
    spec = small_spec(folder)
    outcome = run_campaign(spec, folder / "out", Options(workers=2, progress=False))
    table = pd.read_parquet(folder / "out" / "signatures.parquet")
    fm = exported("test-stand")
    plan = expand(load_spec(spec), (fm.rotor, fm.amb))
    return spec, outcome, table, plan


def signature_columns(table: pd.DataFrame) -> list[str]:
    return [c for c in table.columns if "." in c]


def same_bits(a, b) -> bool:
    """Equal values, NaN equal to NaN, floats compared exactly."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def test_branched_campaign_on_two_workers_equals_cases_run_one_by_one(campaign):
    spec, outcome, table, plan = campaign
    assert outcome.workers == 2
    assert (outcome.total, outcome.ok, outcome.failed) == (6, 5, 1)
    fm = exported("test-stand")
    machine_text = plan.spec.machine.read_text()
    journal = Journal(outcome.out / "journal.jsonl").load()
    cols = signature_columns(table)
    # Two radial AMBs x signatures.analyse's 28 columns (less `amb`), and the measurable features
    # (rotoramb.features) of the case's recording: 35 per axis (Y_s and I*: mean and its slope,
    # 1x-3x amplitude and phase, sub-synchronous line and order, line noise, the noise around 1x-3x
    # and in the sub-synchronous band; I*/Y_s gain and phase, the parity residual; the two coils'
    # mean currents) on four axes, 6 per bearing (orbit semi-axes, ellipticity, direction,
    # touchdown count, contact share) on two.
    assert len(cols) == 2 * 28 + 4 * 35 + 2 * 6
    for case in plan.cases:
        row = table.loc[table["case_id"] == case.id].iloc[0]
        if row["status"] != "ok":
            continue
        assert journal[case.id]["branched"] is True
        alone = tasks.run_case_from_start(case, (fm.rotor, fm.amb), machine_text)["signature"]
        differ = [c for c in cols if not same_bits(row[c], alone[c])]
        assert differ == [], f"{case.params['fault']}: branched and from t = 0 differ in {differ}"
    # The CSV holds the same doubles as the Parquet file.
    csv = pd.read_csv(outcome.out / "signatures.csv")
    floats = [c for c in cols if table[c].dtype == np.float64]
    assert len(floats) > 40 and np.array_equal(csv[floats].to_numpy(), table[floats].to_numpy(), equal_nan=True)
    # Branching used: 1 run-in (the healthy operating point; the axis failure is tunable too) for
    # 6 cases.
    run_ins = (outcome.out / "run_ins.jsonl").read_text().splitlines()
    assert len(run_ins) == 1


def test_failing_case_is_recorded_with_its_error_and_the_others_finish(campaign):
    _, _, table, _ = campaign
    bad = table[table["fault"] == "invalid bias"]
    assert list(bad["status"]) == ["failed"]
    assert "upper.z.fault.sensor_bias" in bad["error"].iloc[0] and "outside its range" in bad["error"].iloc[0]
    assert bad[signature_columns(table)].isna().all(axis=None)
    good = table[table["fault"] != "invalid bias"]
    assert set(good["status"]) == {"ok"} and len(good) == 5
    assert (good["error"] == "").all()
    # Each finished case has the 1x amplitude of a running rotor: micrometres, not zero.
    assert ((good["lower.disp_1x_y_amp"] > 1.0) & (good["lower.disp_1x_y_amp"] < 100.0)).all()


def _campaign_cli(spec: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    """scripts/campaign in its own process group (so a SIGKILL of the group takes its workers)."""
    return subprocess.run(_campaign_cmd(spec, out, *extra), capture_output=True, text=True, timeout=300, start_new_session=True)


def _campaign_cmd(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, str(CAMPAIGN), str(spec), "--out", str(out), "--workers", "2", "--no-progress", *extra]


# Runs a command with SIGINT at its default disposition: a test suite started in the background of
# a non-interactive shell inherits SIGINT ignored, and so would the campaign it starts.
WITH_SIGINT = "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])"


def _interrupt_when_paused(cmd: list[str]) -> tuple[int, str]:
    """Runs the campaign in its own process group with SIGINT at its default, waits until it says
    it is paused (it then records nothing more), sends SIGINT to the group as Ctrl-C in a terminal
    does, and returns (exit code, stderr). A watchdog kills the group after 300 s."""
    proc = subprocess.Popen([sys.executable, "-c", WITH_SIGINT, *cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    watchdog = threading.Timer(300, lambda: os.killpg(proc.pid, signal.SIGKILL))
    watchdog.start()
    try:
        lines = []
        for line in proc.stderr:
            lines.append(line)
            if line.startswith("campaign: paused after"):
                os.killpg(proc.pid, signal.SIGINT)
                break
        lines.append(proc.stderr.read())
        return proc.wait(), "".join(lines)
    finally:
        watchdog.cancel()
        proc.stderr.close()


def test_killed_then_interrupted_campaign_resumes_to_the_same_table(campaign, tmp_path):
    spec, _, reference, plan = campaign
    out = tmp_path / "resumed"
    killed = _campaign_cli(spec, out, "--no-report", "--crash-after", "2")
    assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
    assert len(Journal(out / "journal.jsonl").load()) == 2
    # The second run loses the worker process of its first case (SIGKILL mid-case: Dask's nanny
    # starts a new one and the lost task runs again), records two cases, pauses until that case
    # has run again, and is interrupted there.
    marker = tmp_path / "killed-worker"
    code, stderr = _interrupt_when_paused(_campaign_cmd(spec, out, "--no-report", "--kill-worker-once", str(marker),
                                                        "--pause-after", "2"))
    assert code == 130, stderr[-2000:]
    assert "campaign: paused after 2 cases" in stderr and "interrupted; 2 cases recorded" in stderr
    assert len(Journal(out / "journal.jsonl").load()) == 4
    killed_worker = dict(f.split("=", 1) for f in marker.read_text().split())
    finished = _campaign_cli(spec, out, "--no-report")
    assert finished.returncode == 0, finished.stderr[-2000:]
    lines = (out / "journal.jsonl").read_text().splitlines()
    assert len(lines) == len(plan.cases) == 6  # no case recorded twice: none was redone
    records = Journal(out / "journal.jsonl").load()
    # The case whose worker died was finished by another worker process.
    assert records[killed_worker["case"]]["status"] == "ok"
    assert records[killed_worker["case"]]["worker"] != killed_worker["worker"]
    run_ins = (out / "run_ins.jsonl").read_text().splitlines()
    assert len(run_ins) == 1  # the run-in computed once over the three runs
    resumed = pd.read_parquet(out / "signatures.parquet")
    pd.testing.assert_frame_equal(resumed, reference, check_exact=True)


def test_the_pause_ends_on_a_signal_another_thread_takes():
    """The kernel may hand a process-directed SIGINT to any thread (Dask's event loop runs in one):
    the paused client must still be interrupted. Here the signal goes to a helper thread, sent
    once the main thread is blocked in the pause's select; if the pause did not end, the helper
    interrupts the main thread itself after 10 s and the test fails."""
    from rotoramb.campaign import runner

    main = threading.main_thread()
    ended, fallback = threading.Event(), []

    def deliver():
        syscall = Path(f"/proc/self/task/{main.native_id}/syscall")
        while syscall.read_text().split()[0] not in ("23", "270"):  # blocked in select / pselect6
            time.sleep(0.001)
        signal.pthread_kill(threading.get_ident(), signal.SIGINT)  # to this thread, not the main one
        if not ended.wait(10):
            fallback.append(True)
            signal.pthread_kill(main.ident, signal.SIGINT)

    helper = threading.Thread(target=deliver, daemon=True)
    # Python's own SIGINT handler, as a campaign started from a terminal has it (a suite started in
    # the background of a non-interactive shell inherits SIGINT ignored).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        helper.start()
        with pytest.raises(KeyboardInterrupt):
            runner._wait_for_a_signal()
    finally:
        signal.signal(signal.SIGINT, previous)
    ended.set()
    helper.join()
    assert not fallback, "the pause ended only on a signal to the main thread"


def _chromium() -> str:
    exe = shutil.which("chromium")
    if exe is None:
        pytest.fail("chromium is not installed (scripts/setup installs Debian's chromium)", pytrace=False)
    return exe


def _render(args: list[str], page: Path) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        cmd = [_chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, page.as_uri()]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def _near(pixels: np.ndarray, hex_colour: str, tol: float = 12 / 255) -> int:
    rgb = np.array([int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    return int(np.sum(np.all(np.abs(pixels[..., :3] - rgb) < tol, axis=-1)))


def test_report_renders_in_headless_chromium_with_every_image_loaded(campaign, tmp_path):
    _, outcome, table, plan = campaign
    page = outcome.out / "report.html"
    # One figure per fault with a finished case at the first operating point (not the healthy
    # case, not the failed one).
    figures = len({(r["fault"], r["target"]) for _, r in table.iterrows() if r["status"] == "ok" and r["kind"] != "healthy"})
    assert figures == 4
    dom = _render(["--virtual-time-budget=10000", "--dump-dom"], page)
    assert f'data-images="{figures}/{figures}"' in dom.stdout, dom.stderr[-2000:]
    assert f"images loaded: {figures} of {figures}" in dom.stdout
    shot = tmp_path / "report.png"
    done = _render(["--window-size=1280,2400", "--hide-scrollbars", f"--screenshot={shot}"], page)
    assert shot.is_file() and shot.stat().st_size > 10_000, done.stderr[-2000:]
    import matplotlib.image as mpimg

    pixels = mpimg.imread(shot)
    assert pixels.shape[:2] == (2400, 1280)
    assert float(pixels[..., :3].std()) > 0.05  # not a blank page
    # The figures' fault (red) and healthy (grey) lines are on screen: the images were drawn.
    assert _near(pixels, FAULT_COLOUR) > 500 and _near(pixels, HEALTHY_COLOUR) > 500


def test_large_spec_expands_to_its_grid(campaign):
    spec = load_spec(LARGE)
    fm = exported("test-stand")
    plan: Plan = expand(spec, (fm.rotor, fm.amb))
    ops = len(spec.speeds_rpm) * math.prod(len(v) for v in spec.inputs.values())
    per_op = 1 + sum(len(f.get("targets", [None])) * len(f.get("severity", [1.0])) for f in spec.faults)
    assert len(plan.cases) == ops * per_op >= 200
    # Every fault is tunable (the rotor FMU's axis failure too): one healthy run-in per operating point.
    assert len(plan.groups) == ops
    t_branch = spec.settings.run_in
    for case in plan.cases:
        assert not any(k.endswith("no_force") for k in case.group.start_values)
        if case.params["kind"] == "axis_failure":
            ax = case.params["target"]
            assert case.inject[f"{ax}.fault.no_force"] is True
            assert case.inject[f"{ax}.fault.t_fail"] == pytest.approx(t_branch, abs=1e-12)


def test_journal_drops_a_line_cut_short_by_a_kill(tmp_path):
    path = tmp_path / "journal.jsonl"
    j = Journal(path)
    j.append({"id": "a", "status": "ok", "x": 1.5})
    j.append({"id": "b", "status": "failed", "error": "boom"})
    with open(path, "a") as f:
        f.write('{"id": "c", "status": "o')  # the kill came mid-write
    assert sorted(j.load()) == ["a", "b"]
    j.append({"id": "d", "status": "ok", "x": float("nan")})
    loaded = j.load()
    assert sorted(loaded) == ["a", "b", "d"] and loaded["a"]["x"] == 1.5 and math.isnan(loaded["d"]["x"])
    assert len(path.read_text().splitlines()) == 3


def test_rsm_spec_runs_the_weakened_element_from_the_start_and_scales_the_gains_of_the_machine_file(tmp_path):
    spec = tmp_path / "rsm.toml"
    spec.write_text(f"""
name = "rsm-weak"
machine = "{ROOT / 'examples' / 'rsm.toml'}"
[signature]
run_in = 0.2
duration = 0.2
settle = 0.05
[operating]
speed_rpm = [3600]
[[fault]]
kind = "weakened"
targets = ["weak_element"]
severity = [1e3, 1e5]
[[fault]]
kind = "gain_change"
gain = "A_pr"
targets = ["AMB2"]
severity = [0.5]
""")
    fm = exported("rsm")
    plan = expand(load_spec(spec), (fm.rotor, fm.amb))
    assert [c.params["fault"] for c in plan.cases] == ["healthy", "weakened", "weakened", "gain_change"]
    # The weakened element is the rotor's own (`at_start`): each severity its own run-in with the
    # stiffness as a start value, the gain change branched from the healthy run-in.
    assert len(plan.groups) == 3
    assert plan.cases[3].group is plan.cases[0].group
    for case, k in zip(plan.cases[1:3], (1e3, 1e5)):
        assert case.inject == {} and case.group.start_values["weak_element.rotational_stiffness"] == k
        assert case.group is not plan.cases[0].group
    # examples/rsm.toml's [controller] A_pr = 12000 A/m, halved on both axes of AMB2.
    assert plan.cases[3].inject == {"AMB2.y.A_pr": 6000.0, "AMB2.z.A_pr": 6000.0}
    assert plan.cases[0].start_values["spin.initial_speed"] == pytest.approx(3600 * math.pi / 30, rel=1e-15)


def test_bearing_side_fault_kinds_are_tunable_and_branch_from_the_healthy_run_in(tmp_path):
    spec = tmp_path / "bearing.toml"
    spec.write_text(f"""
name = "bearing-side"
machine = "{ROOT / 'examples' / 'test-stand.toml'}"
[signature]
run_in = 0.1
duration = 0.1
settle = 0.02
[operating]
speed_rpm = [3600]
[[fault]]
kind = "coil_lost"
targets = ["lower.y"]
side = "minus"
delay = 0.01
[[fault]]
kind = "supply_drop"
targets = ["upper.z"]
severity = [0.05]    # 2.4 V: the averaged loop saturates (at 0.5, 24 V, it never does)
[[fault]]
kind = "current_limit"
targets = ["lower.z"]
severity = [0.9]     # A: below the bias of 1 A (a limit above what the loop asks changes nothing)
[[fault]]
kind = "rub"
targets = ["lower_retainer"]
direction = "z"
severity = [1.6e-4]  # m: beyond the clearance of 0.15 mm (the healthy orbit, a few um, touches nothing at 0.1 mm)
""")
    fm = exported("test-stand")
    plan = expand(load_spec(spec), (fm.rotor, fm.amb))
    assert [c.params["fault"] for c in plan.cases] == ["healthy", "coil_lost", "supply_drop", "current_limit", "rub"]
    # Every one tunable in the rotor FMU's model description: one healthy run-in for all.
    assert len(plan.groups) == 1
    t_b = 0.1
    assert plan.cases[1].inject == {"lower.y.fault.coil_minus_lost": True, "lower.y.fault.t_coil": pytest.approx(t_b + 0.01)}
    assert plan.cases[2].inject == {"upper.z.fault.supply_factor": 0.05, "upper.z.fault.t_supply": pytest.approx(t_b)}
    assert plan.cases[3].inject == {"lower.z.fault.current_limited": True, "lower.z.fault.current_limit": 0.9,
                                    "lower.z.fault.t_limit": pytest.approx(t_b)}
    assert plan.cases[4].inject == {"lower_retainer.fault.offset_z": 1.6e-4, "lower_retainer.fault.t_rub": pytest.approx(t_b)}
    # Branched from the saved run-in through the C ABI, each case equals the same case run from
    # t = 0, bit for bit, and differs from the healthy case: the fault acted.
    machine_text = plan.spec.machine.read_text()
    start = tasks.run_in(plan.groups[0], (fm.rotor, fm.amb))
    healthy = tasks.run_case(plan.cases[0], start, (fm.rotor, fm.amb), machine_text)["signature"]
    cols = [c for c in healthy if "." in c]
    for case in plan.cases[1:]:
        branched = tasks.run_case(case, start, (fm.rotor, fm.amb), machine_text)["signature"]
        alone = tasks.run_case_from_start(case, (fm.rotor, fm.amb), machine_text)["signature"]
        label = case.params["fault"]
        assert [c for c in cols if not same_bits(branched[c], alone[c])] == [], label
        assert any(not same_bits(branched[c], healthy[c]) for c in cols), f"{label}: no change from healthy"


def test_sensor_and_sampling_fault_kinds_expand_to_tunable_values_and_act_in_a_branched_run(tmp_path):
    """The kinds sensor_noise, sensor_drift, runout, sensor_dead, lost_samples and jitter set the
    FMUs' variables the spec names (onsets at the branch point + delay), all tunable: one healthy
    run-in. Branched through the campaign's Pair, lost samples of probability 1 from the branch
    point count one lost sample per communication step (the step is T2), and a dead sensor's Ys
    reads 0 from its time."""
    spec = tmp_path / "sensor-faults.toml"
    spec.write_text(f"""
name = "sensor-faults"
machine = "{ROOT / 'examples' / 'test-stand.toml'}"
[signature]
run_in = 0.02
duration = 0.01
settle = 0.0
[operating]
speed_rpm = [3000]
[[fault]]
kind = "sensor_noise"
targets = ["upper.y"]
severity = [1e-6]
seed = 7
[[fault]]
kind = "sensor_drift"
targets = ["lower.z"]
severity = [1e-4]
delay = 0.001
[[fault]]
kind = "runout"
targets = ["upper.z"]
severity = [2e-6]
phase = 0.5
harmonic = 2
[[fault]]
kind = "sensor_dead"
targets = ["lower.y"]
[[fault]]
kind = "lost_samples"
targets = ["upper.y"]
severity = [1.0]
seed = 3
[[fault]]
kind = "jitter"
targets = ["upper.z"]
severity = [5e-6]
""")
    fm = exported("test-stand")
    plan = expand(load_spec(spec), (fm.rotor, fm.amb))
    t_b = 0.02
    injects = {c.params["kind"]: c.inject for c in plan.cases}
    assert injects == {
        "healthy": {},
        "sensor_noise": {"upper.y.fault.sensor_noise": 1e-6, "upper.y.fault.noise_seed": 7},
        "sensor_drift": {"lower.z.fault.sensor_drift": 1e-4, "lower.z.fault.t_drift": pytest.approx(t_b + 0.001, abs=1e-15)},
        "runout": {"upper.z.fault.runout_2x": 2e-6, "upper.z.fault.runout_2x_phase": 0.5},
        "sensor_dead": {"lower.y.fault.sensor_dead": True, "lower.y.fault.t_dead": pytest.approx(t_b, abs=1e-15)},
        "lost_samples": {"upper.y.fault.lost_samples": 1.0, "upper.y.fault.t_lost": pytest.approx(t_b, abs=1e-15),
                         "upper.y.fault.lost_seed": 3},
        "jitter": {"upper.z.fault.jitter": 5e-6, "upper.z.fault.t_jitter": pytest.approx(t_b, abs=1e-15)},
    }
    assert len(plan.groups) == 1  # all tunable: one healthy run-in

    from rotoramb.campaign.pair import Pair
    case = next(c for c in plan.cases if c.params["kind"] == "lost_samples")
    dead = next(c for c in plan.cases if c.params["kind"] == "sensor_dead")
    n_run_in, n_case = case.group.n_run_in, case.n_case
    with Pair((fm.rotor, fm.amb), case.group.step) as pair:
        pair.initialize(case.start_values)
        pair.advance(n_run_in)
        pair.inject({**case.inject, **dead.inject})
        rec = pair.recorder(["upper.y.samples_lost", "lower.y.Ys", "upper.y.Ys"], n_case + 1)
        pair.advance(n_case, rec)
        values = rec.values()
    assert list(values["upper.y.samples_lost"]) == list(range(n_case + 1))
    assert np.all(values["lower.y.Ys"] == 0.0)
    assert np.any(values["upper.y.Ys"] != 0.0)


def test_crack_and_misalignment_kinds_branch_from_the_healthy_run_in(tmp_path):
    spec = tmp_path / "rsm-structural.toml"
    spec.write_text(f"""
name = "rsm-structural"
machine = "{ROOT / 'examples' / 'rsm.toml'}"
[signature]
run_in = 0.2
duration = 0.2
settle = 0.05
[signature.parameters]
"crack.x" = 8.0
[operating]
speed_rpm = [3600]
[[fault]]
kind = "crack"
angle = 0.5
severity = [0.1, 0.3]
[[fault]]
kind = "misalignment"
targets = ["weak_element"]
offset = 1e-4
severity = [0.01]
""")
    fm = exported("rsm")
    plan = expand(load_spec(spec), (fm.rotor, fm.amb))
    assert [c.params["fault"] for c in plan.cases] == ["healthy", "crack", "crack", "misalignment"]
    assert len(plan.groups) == 1  # all tunable: one healthy run-in for the four cases
    assert plan.cases[0].start_values["crack.x"] == 8.0
    assert plan.cases[2].inject == {"crack.depth": 0.3, "crack.angle": 0.5, "crack.switching": False, "crack.t_onset": 0.2}
    assert plan.cases[3].inject == {"weak_element.misalignment.angle": 0.01, "weak_element.misalignment.offset": 1e-4,
                                    "weak_element.misalignment.runout": 0.0, "weak_element.misalignment.t_onset": 0.2}


def test_probes_whose_lines_meet_in_the_speed_range_are_refused(tmp_path):
    # At 3000 rpm a 75 Hz probe's sidebands f_rot - f_p and 2 f_rot - f_p are both 25 Hz
    # (f_p = 1.5 f_rot): they cannot be told apart, so the spec is refused naming the probe and the
    # two lines; at 135 Hz every line stays apart; an amplitude without its frequency is named.
    def spec(params: str) -> Path:
        p = tmp_path / "probe.toml"
        p.write_text(f'name = "p"\nmachine = "{ROOT / "examples" / "test-stand.toml"}"\n[signature]\nrun_in = 0.2\n'
                     f'duration = 1.0\nsettle = 0.3\n[signature.parameters]\n{params}\n[operating]\nspeed_rpm = [3000, 3600]\n')
        return p

    with pytest.raises(SpecError, match=r"lower.z at 75 Hz.*probe1_sb\dm at 2\d.* Hz and probe1_sb\dm at 2\d"):
        load_spec(spec('"lower.z.probe.amplitude" = 0.1\n"lower.z.probe.frequency" = 75.0'))
    assert load_spec(spec('"lower.z.probe.amplitude" = 0.1\n"lower.z.probe.frequency" = 135.0')).settings.parameters
    with pytest.raises(SpecError, match="lower.z.probe.frequency"):
        load_spec(spec('"lower.z.probe.amplitude" = 0.1'))


def test_a_probe_clash_narrower_than_the_speed_grid_is_found(tmp_path):
    # A 500 Hz probe over 5400-6320 rpm (85.5-110.6 Hz with the 5% margin): its lines meet only at
    # f_rot = 100 Hz, 3x against the sideband f_p - 2 f_rot, whose spacing changes by 5 per Hz of
    # f_rot. Over a 20 s window they clash while within 0.1 Hz, i.e. for 0.04 Hz (2.4 rpm) of f_rot:
    # the speeds checked must be finer than that, the window's resolution sets how fine.
    p = tmp_path / "narrow.toml"
    p.write_text(f'name = "p"\nmachine = "{ROOT / "examples" / "test-stand.toml"}"\n[signature]\nrun_in = 0.2\n'
                 'duration = 20.5\nsettle = 0.5\n[signature.parameters]\n"lower.z.probe.amplitude" = 0.1\n'
                 '"lower.z.probe.frequency" = 500.0\n[operating]\nspeed_rpm = [5400, 6320]\n')
    with pytest.raises(SpecError, match=r"at (5999|600\d) rpm over the 20 s window: (3x.*probe1_sb2m|probe1_sb2m.*3x)"):
        load_spec(p)
    p.write_text(p.read_text().replace("6320", "5600"))  # up to 98 Hz with the margin: apart
    assert load_spec(p).speeds_rpm == (5400.0, 5600.0)


def test_unpacked_fmus_are_removed_by_discard_at_exit_and_after_a_killed_process(tmp_path):
    """The FMUs a process unpacks live in a folder of its own: `discard` removes one, a worker
    process's exit removes all (multiprocessing skips atexit), and a process killed with SIGKILL
    leaves a folder that the next process to unpack sweeps."""
    fm = exported("test-stand")
    code = f"""
import os, sys
sys.path.insert(0, {str(ROOT / 'scripts')!r})
from rotoramb.campaign import pair
fmus = ({str(fm.rotor)!r}, {str(fm.amb)!r})
with pair.Pair(fmus, 1e-4):
    pass
root = pair.UNPACKED.root()
print(root, flush=True)
assert len(os.listdir(root)) == 2, os.listdir(root)
pair.discard(fmus[:1])
assert len(os.listdir(root)) == 1, os.listdir(root)
if sys.argv[1] == "kill":
    os.kill(os.getpid(), 9)
"""
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code, "exit"], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert not Path(done.stdout.strip()).exists()

    killed = subprocess.run([sys.executable, "-c", code, "kill"], env=env, capture_output=True, text=True)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    left = Path(killed.stdout.strip())
    assert left.is_dir() and left.parent == tmp_path

    worker = f"""
import multiprocessing, sys
sys.path.insert(0, {str(ROOT / 'scripts')!r})
from rotoramb.campaign import pair

def child(q):
    pair.unpack({str(fm.amb)!r}, "amb")
    q.put(pair.UNPACKED.root())

if __name__ == "__main__":
    q = multiprocessing.get_context("spawn").Queue()
    p = multiprocessing.get_context("spawn").Process(target=child, args=(q,))
    p.start(); root = q.get(); p.join()
    print(root)
"""
    script = tmp_path / "worker.py"
    script.write_text(worker)
    spawned = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True)
    assert spawned.returncode == 0, spawned.stderr
    assert not Path(spawned.stdout.strip()).exists(), "a worker process's folder outlived it"
    assert not left.exists(), "the killed process's folder was not swept"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith("rotoramb-fmus-")] == []
