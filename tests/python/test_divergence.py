"""Diverging simulations and unbounded requests through FMPy's FMU2Slave, on the test stand's
FMUs with debug logging off: a run that leaves the model's range stops with fmi2Discard and a
logged reason (never NaN, never a hang), fmi2GetRealStatus(fmi2LastSuccessfulTime) says how far
it got, and the outputs up to there stay finite; a communication step too long for one call is
refused with fmi2Error and the instance goes on."""

import math
import time

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import exported
from test_bad_inputs import Unit

FMI2_DISCARD, FMI2_ERROR = 2, 3
FMI2_LAST_SUCCESSFUL_TIME = 2
STEP_BUDGET_S = 2.0  # wall time of the slowest single fmi2DoStep allowed here


@pytest.fixture(scope="module")
def paths():
    fm = exported("test-stand")
    return {"rotor": fm.rotor, "amb": fm.amb}


def _last_successful_time(u):
    from ctypes import byref, c_double

    value = c_double(math.nan)
    status = u.slave.fmi2GetRealStatus(u.slave.component, FMI2_LAST_SUCCESSFUL_TIME, byref(value))
    assert status == 0
    return value.value


class Run:
    """A coupled run on the documented Jacobi schedule until a step is refused."""

    def __init__(self, paths, tmp, amb_parameters, rotor_parameters):
        self.rotor = Unit(paths["rotor"], tmp / "rotor")
        self.amb = Unit(paths["amb"], tmp / "amb")
        for u, params in ((self.rotor, rotor_parameters), (self.amb, amb_parameters)):
            for name, value in params.items():
                u.slave.setReal(u.vr(name), [value])
            u.initialize()
        self.links = [(self.rotor, self.amb, n) for n in self.amb.vars if n.endswith(".Ys") and n in self.rotor.vars]
        self.links += [(self.amb, self.rotor, n) for n in self.rotor.vars if n.endswith((".Icc_plus", ".Icc_minus"))]

    def exchange(self):
        for src, dst, n in self.links:
            dst.slave.setReal(dst.vr(n), src.slave.getReal(src.vr(n)))

    def until_refused(self, steps):
        """Steps until a doStep fails; returns (failing unit, status, step index, slowest call)."""
        h, slowest = self.rotor.h, 0.0
        for k in range(steps):
            self.exchange()
            for u in (self.amb, self.rotor):
                t0 = time.perf_counter()
                try:
                    u.slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
                except FMICallException as e:
                    return u, e.status, k, max(slowest, time.perf_counter() - t0)
                slowest = max(slowest, time.perf_counter() - t0)
                assert np.all(np.isfinite(u.slave.getReal(u.outputs()))), f"non-finite output after step {k}"
        return None, 0, steps, slowest

    def free(self):
        self.rotor.free()
        self.amb.free()


RADIAL = ["lower.y", "lower.z", "upper.y", "upper.z"]
SPIN = {"spin.initial_speed": 300.0}  # the imbalance disturbs the otherwise exact centre
DIVERGING = [
    ("negative stiffness gain A_pr = -6000 A/m", {f"{c}.A_pr": -6000.0 for c in RADIAL}),
    ("gain 1000 times too high, A_pr = 6e6 A/m", {f"{c}.A_pr": 6e6 for c in RADIAL}),
    ("negative damping gain B_dif = -5 A s/m", {f"{c}.B_dif": -5.0 for c in RADIAL}),
]


@pytest.mark.parametrize("label, gains", DIVERGING, ids=[d[0] for d in DIVERGING])
def test_wrong_gains_end_in_a_discard_with_the_reason(label, gains, paths, tmp_path):
    """The unstable loop drives the rotor through its retainer clearance (0.15 mm) until the
    magnets' force, growing as 1 / gap^2, pushes it to the magnet gap (0.3 mm): the rotor FMU
    discards the step, says why and where, and reports the last time it reached."""
    run = Run(paths, tmp_path, gains, SPIN)
    try:
        unit, status, k, slowest = run.until_refused(3000)
        assert unit is run.rotor and status == FMI2_DISCARD, f"{label}: ran {k} steps without a discard"
        # FMPy's logger proxy may hand a message to either unit's callback: read both logs.
        log = run.rotor.log + run.amb.log
        reasons = [m for s, _, m in log if s == FMI2_DISCARD]
        assert reasons and "reached the magnets" in reasons[-1] and "outside the model" in reasons[-1], log
        t_last = _last_successful_time(unit)
        assert k * unit.h <= t_last < (k + 1) * unit.h, (t_last, k)
        assert f"t = {t_last}" in reasons[-1]
        assert np.all(np.isfinite(unit.slave.getReal(unit.outputs())))
        assert slowest < STEP_BUDGET_S
        print(f"{label}: fmi2Discard at step {k}, {reasons[-1]!r}")
    finally:
        run.free()


@pytest.mark.parametrize("label, inputs", [
    ("drive torque 1e12 N m", {"drive.torque": 1e12}),
    ("base acceleration 1e6 m/s2", {"base.acceleration_y": 1e6}),
    ("current command 1e150 A", {"lower.y.Icc_plus": 1e150, "lower.y.Icc_minus": 0.0}),
], ids=["torque", "base", "current"])
def test_rotor_driven_out_of_range_discards(label, inputs, paths, tmp_path):
    u = Unit(paths["rotor"], tmp_path)
    try:
        u.initialize()
        for name, value in inputs.items():
            u.slave.setReal(u.vr(name), [value])
        for k in range(1000):
            try:
                u.slave.doStep(currentCommunicationPoint=k * u.h, communicationStepSize=u.h)
            except FMICallException as e:
                assert e.status == FMI2_DISCARD, label
                break
            assert np.all(np.isfinite(u.slave.getReal(u.outputs()))), label
        else:
            pytest.fail(f"{label}: no discard in 1000 steps")
        reasons = [m for s, _, m in u.log if s == FMI2_DISCARD]
        assert reasons and "outside the model" in reasons[-1], u.log
        print(f"{label}: fmi2Discard at step {k}, {reasons[-1]!r}")
        u.slave.reset()
        u.initialize()
        u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=u.h)
    finally:
        u.free()


@pytest.mark.parametrize("fmu, limit_words", [("rotor", "exceeds this model's limit"), ("amb", "exceeds this model's limit")])
@pytest.mark.parametrize("step", [1e6, 1e300])
def test_a_step_too_long_for_one_call_is_refused_quickly(fmu, limit_words, step, paths, tmp_path):
    u = Unit(paths[fmu], tmp_path)
    try:
        u.initialize()
        t0 = time.perf_counter()
        with pytest.raises(FMICallException) as e:
            u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=step)
        assert time.perf_counter() - t0 < 0.1
        assert e.value.status == FMI2_ERROR
        errors = [m for s, _, m in u.log if s == FMI2_ERROR]
        assert errors and limit_words in errors[-1] and "communicationStepSize" in errors[-1], u.log
        print(f"{fmu}: doStep of {step} s: fmi2Error, {errors[-1]!r}")
        # Refused, not failed: the instance steps on from the same point.
        for k in range(3):
            u.slave.doStep(currentCommunicationPoint=k * u.h, communicationStepSize=u.h)
    finally:
        u.free()


def test_the_longest_allowed_step_completes_in_bounded_time(paths, tmp_path):
    """1 s in one call (10000 steps of the default integrator.max_step = 100 us; the limit is
    20000), the magnets switched off: well within a few seconds."""
    u = Unit(paths["rotor"], tmp_path)
    try:
        u.initialize()
        for n in u.vars:
            if n.endswith((".Icc_plus", ".Icc_minus")):
                u.slave.setReal(u.vr(n), [0.0])
        t0 = time.perf_counter()
        u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
        assert time.perf_counter() - t0 < 10.0
        assert np.all(np.isfinite(u.slave.getReal(u.outputs())))
    finally:
        u.free()
