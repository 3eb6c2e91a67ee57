"""Interoperability: the coupled test stand in three independent FMI masters, and its SSP package
(`fmu-export` writes `<name>.ssp` beside the two FMUs) in two SSP loaders.

Three masters, one schedule (docs/conformance.md), bit-identical results. An FMPy master on
`FMU2Slave` (below), libcosim's fixed-step algorithm (`libcosimpy`, the FMUs added one by one and
connected by name) and a Rust master on the `fmi` crate (tests/examples/cosim_master.rs) follow
libcosim's schedule: parameters set in the first initialization sweep, one sweep per FMU (set the
pending values, read the outputs, then transfer every output to the input of the same name),
exit initialization, read and transfer; then at every communication point t_k, for every FMU: set
the transferred inputs, fmi2DoStep(t_k, t_{k+1} - t_k), read the outputs; then transfer. The
communication points are integer nanoseconds converted to seconds, t_k = (k * 100000) / 1e9, as
libcosim computes them: the rotor's integrator ends every step exactly on t_k + h, so a master
that computes t_k as k * 1e-4 instead (rotoramb.cosim does) differs in the last bit of about a
third of the points and, through it, by about 1e-11 m in the sensors. With the same doubles in
the same calls, the FMUs are deterministic, so every Real output of both FMUs at every step must
be bit-identical in the three masters; the comparison is of the bits, not of printed digits (the
Rust master prints Rust's shortest round-trip form, which parses back to the same double).
Scenarios: levitation from the lower axial stops and a short run-up under a constant drive torque.

SSP: FMPy's SSP master (`fmpy.ssp.simulate_ssp`) and libcosim's SSP loader. libcosim from the .ssp
runs the same schedule and must give the same bits as the three masters. simulate_ssp starts
differently: it starts every connector at 0.0 and copies outputs only after a step, so in the first
step the controller samples Ys = 0 and the coils get 0 A. That is a one-step disturbance of a stable
loop: the difference peaks in the lift-off transient (a few um of the 250 um lift) and decays to
below the three-level amplifiers' switching noise (axial.x.Ys has a std of about 0.12 um once
levitated). Hence its tolerances (10 um overall, 0.1 um over the last 20 ms, and decayed to < 20% of
its peak); the radial sensors, which no start value moves, must agree exactly (all 0).
"""

import math
import os
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import EXAMPLES, ROOT
from machine_file import MachineFile, quantity
from rotoramb import fmus
from rotoramb.cosim import cosimulate

STOP = 0.1
PARAMS = {"start_on_stops": True}
STEP_NS = 100_000  # the test stand's T2, which the schedule's step must be
STEPS = 1000
SCENARIOS = {
    "levitation": {"start_on_stops": True},
    # From 100 rad/s under 3 N m, levitated from the centre: the imbalance whirls the rotor.
    "run-up": {"spin.initial_speed": 100.0, "drive.torque": 3.0},
}


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """fmu-export run by hand into a fresh folder: the two FMUs and the .ssp."""
    fmus.build()
    out = tmp_path_factory.mktemp("ssp")
    proc = subprocess.run([str(fmus.EXPORTER), str(EXAMPLES["test-stand"]), "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    name = fmus.machine_name(EXAMPLES["test-stand"])
    return out / f"{name}-rotor.fmu", out / f"{name}-amb.fmu", out / f"{name}.ssp"


@pytest.fixture(scope="module")
def machine():
    return MachineFile(EXAMPLES["test-stand"])


@pytest.fixture(scope="module")
def reference(package, machine):
    rotor, amb, _ = package
    record = [f"{c.name}.Ys" for c in machine.channels]
    return cosimulate([rotor, amb], stop_time=STOP, step_size=machine.T2, record=record, parameters=PARAMS)


def test_ssd_is_valid_and_connects_equal_names(package, machine):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(package[2]), validate=True)  # against FMPy's copy of the SSP 1.0 schema
    assert ssd.version == "1.0"
    comps = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in comps.items()} == {"rotor": f"resources/{package[0].name}", "amb": f"resources/{package[1].name}"}
    links = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    want = set()
    for c in machine.channels:
        want.add(("rotor", f"{c.name}.Ys", "amb", f"{c.name}.Ys"))
        want |= {("amb", f"{c.name}.{q}", "rotor", f"{c.name}.{q}") for q in ("Icc_plus", "Icc_minus")}
    assert links == want
    kinds = {(c.name, k.name): k.kind for c in comps.values() for k in c.connectors}
    assert all(kinds[(e, n)] == "input" for _, _, e, n in want) and all(kinds[(s, n)] == "output" for s, n, _, _ in want)
    assert ("rotor", "axial.x.position") in kinds and ("rotor", "drive.speed") not in kinds  # unconnected inputs stay out


def _compare(t, values, ref, machine, label):
    """values[name][k] at t[k] == ref.time[k]; the difference from the start disturbance."""
    assert np.allclose(t, ref.time[: len(t)], rtol=0, atol=1e-12), label
    late = t >= 0.08
    for c in machine.channels:
        n = f"{c.name}.Ys"
        a, b = values[n], ref[n][: len(t)]
        d = np.abs(a - b)
        if not n.startswith("axial."):  # no spin, no imbalance, no lateral load: exactly centred in all three
            assert np.all(a == 0.0) and np.all(b == 0.0), (label, n)
            continue
        # The disturbance (one step of 0 A and one sample of Ys = 0) moves the lift-off by a few um
        # of the 250 um travel ...
        assert d.max() < 10e-6, (label, n, d.max())
        # ... and decays in the stable loop to the level of the amplifiers' switching noise.
        assert d[late].max() < 0.1e-6, (label, n, d[late].max())
        assert d[late].max() < 0.2 * d.max() or d.max() < 1e-9, (label, n)


def test_fmpy_ssp_master_agrees_with_rotoramb_cosim(package, machine, reference):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    h = machine.T2
    params = ParameterSet(parameters=[Parameter(name=f"rotor.{k}", type="Boolean" if isinstance(v, bool) else "Real", value=v)
                                      for k, v in PARAMS.items()])
    # simulate_ssp steps while time < stop_time with time += h: stop half a step early for 1000 steps.
    r = simulate_ssp(str(package[2]), stop_time=STOP - h / 2, step_size=h, parameter_set=params)
    assert len(r) == round(STOP / h)
    # Row k holds the values after the step from t_k, i.e. at t_{k+1}.
    t = np.concatenate([[0.0], r["time"] + h])
    values = {f"{c.name}.Ys": np.concatenate([[reference[f"{c.name}.Ys"][0]], r[f"rotor.{c.name}.Ys"]]) for c in machine.channels}
    _compare(t, values, reference, machine, "fmpy.ssp")


def test_libcosim_runs_the_ssp_with_the_same_bits(package, tmp_path):
    """libcosim's SSP loader (connections from the .ssd, step STEP_NS) runs the documented
    schedule: every Real output of both FMUs at every step equals the FMPy master's bit for bit."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    paths, params = package[:2], SCENARIOS["levitation"]
    mds = [read_model_description(str(p)) for p in paths]
    ex = CosimExecution.from_ssp_file(ssp_path=str(package[2]), step_size=STEP_NS)
    assert ex.num_slaves() == 2
    indices = [ex.slave_index_from_instance_name(n) for n in ("rotor", "amb")]
    for i, md in zip(indices, mds):
        _libcosim_parameters(ex, i, md, params)
    names = [v.name for md in mds for v in real_outputs(md)]
    got = _libcosim_run(ex, indices, mds, STEPS)
    assert_bit_identical(got, fmpy_master(paths, params, STEPS, tmp_path), names, "libcosim from the .ssp vs FMPy")


# --- Three masters, one schedule --------------------------------------------------------------

def communication_point(k):
    """t_k in seconds from integer nanoseconds, as libcosim converts its time points."""
    return (k * STEP_NS) / 1e9


def real_outputs(md):
    return [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


class _Slave:
    """One FMU2Slave: its outputs as last read and the inputs to set before its next call."""

    def __init__(self, path, tmp):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.inputs = {v.name: v for v in self.md.modelVariables if v.causality == "input"}
        self.output_vrs = [v.valueReference for v in real_outputs(self.md)]
        self.output_names = [v.name for v in real_outputs(self.md)]
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path), unzipdir=str(tmp)),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=path.stem)
        self.outputs = []
        self.pending = {}

    def start(self):
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()

    def set_parameters(self, parameters):
        for name, value in parameters.items():
            if name not in self.vars:
                continue
            if isinstance(value, bool):
                self.slave.setBoolean([self.vars[name].valueReference], [value])
            else:
                self.pending[self.vars[name].valueReference] = float(value)

    def flush_inputs(self):
        if self.pending:
            vrs = list(self.pending)
            self.slave.setReal(vrs, [self.pending[v] for v in vrs])
        self.pending = {}

    def read_outputs(self):
        self.outputs = self.slave.getReal(self.output_vrs)


def _transfer(slaves):
    for src in slaves:
        for dst in slaves:
            if dst is not src:
                for name, value in zip(src.output_names, src.outputs):
                    if name in dst.inputs:
                        dst.pending[dst.inputs[name].valueReference] = value


def fmpy_master(paths, parameters, steps, tmp):
    """The documented schedule on FMPy's FMU2Slave; every Real output after each step."""
    slaves = [_Slave(p, tmp / p.stem) for p in paths]
    try:
        for s in slaves:
            s.start()
        for sweep in range(len(slaves)):
            for s in slaves:
                if sweep == 0:
                    s.set_parameters(parameters)
                s.flush_inputs()
                s.read_outputs()
            _transfer(slaves)
        for s in slaves:
            s.slave.exitInitializationMode()
            s.read_outputs()
        _transfer(slaves)
        rows = []
        for k in range(steps):
            t, t_next = communication_point(k), communication_point(k + 1)
            for s in slaves:
                s.flush_inputs()
                s.slave.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
                s.read_outputs()
            rows.append([v for s in slaves for v in s.outputs])
            _transfer(slaves)
        for s in slaves:
            s.slave.terminate()
        return np.array(rows)
    finally:
        for s in slaves:
            s.slave.freeInstance()


def _libcosim_parameters(ex, index, md, parameters):
    vars_ = {v.name: v for v in md.modelVariables}
    for name, value in parameters.items():
        if name in vars_:
            if isinstance(value, bool):
                ex.boolean_initial_value(index, vars_[name].valueReference, value)
            else:
                ex.real_initial_value(index, vars_[name].valueReference, float(value))


def _libcosim_connect_by_name(ex, indices, mds):
    for a, b in ((0, 1), (1, 0)):
        inputs = {v.name: v for v in mds[b].modelVariables if v.causality == "input" and v.type == "Real"}
        for v in real_outputs(mds[a]):
            if v.name in inputs:
                ex.connect_real_variables(indices[a], v.valueReference, indices[b], inputs[v.name].valueReference)


def _libcosim_run(ex, indices, mds, steps):
    from libcosimpy.CosimObserver import CosimObserver

    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    vrs = [[v.valueReference for v in real_outputs(md)] for md in mds]
    rows = []
    for k in range(steps):
        assert ex.step(), f"libcosim: step {k} failed"
        assert ex.status().current_time == (k + 1) * STEP_NS
        rows.append([x for i, v in zip(indices, vrs) for x in obs.last_real_values(i, v)])
    return np.array(rows)


def libcosim_master(paths, parameters, steps):
    """libcosim's fixed-step algorithm (step STEP_NS), the two FMUs connected by name."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    mds = [read_model_description(str(p)) for p in paths]
    ex = CosimExecution.from_step_size(step_size=STEP_NS)
    indices = [ex.add_local_slave(CosimLocalSlave(fmu_path=str(p), instance_name=p.stem)) for p in paths]
    _libcosim_connect_by_name(ex, indices, mds)
    for i, md in zip(indices, mds):
        _libcosim_parameters(ex, i, md, parameters)
    return _libcosim_run(ex, indices, mds, steps)


def _cli_value(value):
    return ("true" if value else "false") if isinstance(value, bool) else repr(float(value))


def rust_master(paths, parameters, steps):
    """tests/examples/cosim_master.rs (the `fmi` crate), built here if cargo test has not."""
    env = {k: v for k, v in os.environ.items() if k != "CARGO_TARGET_DIR"}
    build = subprocess.run(["cargo", "build", "--release", "-q", "-p", "integration-tests", "--example", "cosim_master"],
                           cwd=ROOT, env=env, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    binary = ROOT / "target" / "release" / "examples" / "cosim_master"
    args = [str(binary), str(paths[0]), str(paths[1]), str(STEP_NS), str(steps)]
    args += [f"{k}={_cli_value(v)}" for k, v in parameters.items()]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    mds = [read_model_description(str(p)) for p in paths]
    assert lines[0].split() == [f"{p.stem}.{v.name}" for p, md in zip(paths, mds) for v in real_outputs(md)]
    return np.array([[float(x) for x in line.split()] for line in lines[1:]])


def assert_bit_identical(a, b, names, label):
    assert a.shape == b.shape, (label, a.shape, b.shape)
    diff = a.view(np.uint64) != b.view(np.uint64)
    if diff.any():
        k, j = np.argwhere(diff)[0]
        pytest.fail(f"{label}: first difference at step {k + 1}, {names[j]}: {a[k, j]!r} vs {b[k, j]!r}")


@pytest.fixture(scope="module")
def output_names(package):
    return [v.name for p in package[:2] for v in real_outputs(read_model_description(str(p)))]


@pytest.fixture(scope="module", params=list(SCENARIOS))
def three_masters(request, package, tmp_path_factory):
    paths, params = package[:2], SCENARIOS[request.param]
    return request.param, {
        "fmpy": fmpy_master(paths, params, STEPS, tmp_path_factory.mktemp("fmpy")),
        "libcosim": libcosim_master(paths, params, STEPS),
        "rust": rust_master(paths, params, STEPS),
    }


def test_three_masters_give_bit_identical_outputs(three_masters, output_names):
    scenario, runs = three_masters
    assert runs["fmpy"].shape == (STEPS, len(output_names))
    assert np.all(np.isfinite(runs["fmpy"]))
    assert_bit_identical(runs["libcosim"], runs["fmpy"], output_names, f"{scenario}: libcosim vs FMPy")
    assert_bit_identical(runs["rust"], runs["fmpy"], output_names, f"{scenario}: Rust (fmi crate) vs FMPy")


def test_the_compared_runs_levitate_and_run_up(three_masters, output_names, machine):
    """What the bit-identical runs show: the rotor lifts off its stops to the axial centre; the
    spin follows the torque balance (17), d omega / dt = (M_B - c1 omega) / I_p, with the test
    stand's resistance c1 (machine file) and its polar inertia (the modal report)."""
    scenario, runs = three_masters
    col = {n: j for j, n in enumerate(output_names)}
    x = runs["fmpy"]
    if scenario == "levitation":
        ys = x[:, col["axial.x.Ys"]]
        assert ys[0] < -200e-6 and abs(ys[-1]) < 5e-6, (ys[0], ys[-1])
    else:
        ip, c1 = 5.9963e-3, quantity(machine.raw["spin"]["resistance_linear"])
        t = STEPS * STEP_NS / 1e9
        expected = 3.0 / c1 + (100.0 - 3.0 / c1) * math.exp(-c1 * t / ip)
        assert x[-1, col["spin.speed"]] == pytest.approx(expected, rel=1e-3)
        assert np.abs(x[:, col["upper.y.displacement"]]).max() > 0.0


def test_rotor_outputs_in_initialization_mode_are_those_of_the_initial_state(package, tmp_path):
    """A master that reads the outputs before fmi2ExitInitializationMode (libcosim does, in its
    initialization sweeps) gets the initial state of the parameters set so far: with
    start_on_stops the rotor rests on its lower axial stop, 250.75 um below the centre."""
    s = _Slave(package[0], tmp_path)
    try:
        s.start()
        s.slave.setBoolean([s.vars["start_on_stops"].valueReference], [True])
        s.read_outputs()
        during = list(s.outputs)
        s.slave.exitInitializationMode()
        s.read_outputs()
        assert during == s.outputs
        assert s.outputs[s.output_names.index("axial.x.Ys")] == pytest.approx(-250.75e-6, abs=0.01e-6)
    finally:
        s.slave.freeInstance()
