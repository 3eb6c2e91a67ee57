"""The FMUs under an adversarial master through FMPy: a long warning reaches FMPy's logger (which
formats each call into 2048 bytes) whole, a start time no T2 resolves and a corrupted FMU state are
refused with fmi2Error and their reason, and the instance goes on."""

import pytest
from fmpy.fmi1 import FMICallException

from conftest import exported
from test_bad_inputs import Unit

FMI2_WARNING = 1
FMPY_BUFFER = 2048


def test_a_long_warning_reaches_fmpy_whole(tmp_path):
    u = Unit(exported("rsm").amb, tmp_path)
    try:
        u.slave.setDebugLogging(True, [])
        u.initialize()
        # [0.4, 1.1] T2 holds every channel's first sample instant inside a step: T2 or 50 us.
        u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.4 * u.h)
        u.slave.doStep(currentCommunicationPoint=0.4 * u.h, communicationStepSize=0.7 * u.h)
        warnings = [m for status, _, m in u.log if status == FMI2_WARNING]
        assert len(warnings) > 1, u.log
        assert all(len(m.encode()) < FMPY_BUFFER - 1 for m in warnings), [len(m) for m in warnings]
        text = "\n".join(warnings)
        channels = [v.name[: -len(".Ys")] for v in u.md.modelVariables if v.name.endswith(".Ys")]
        assert len(channels) == 10
        for channel in channels:
            assert f"channel {channel}: sample instant" in text, (channel, text)
    finally:
        u.free()


def test_a_start_time_no_sample_period_resolves_is_refused(tmp_path):
    u = Unit(exported("test-stand").amb, tmp_path)
    try:
        with pytest.raises(FMICallException):
            u.slave.setupExperiment(startTime=2e15)
        assert any("the latest time at which T2 = 1 s is resolved" in m for _, _, m in u.log), u.log
        u.initialize()
        u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=u.h)
    finally:
        u.free()


def test_a_corrupted_state_is_refused_and_the_instance_goes_on(tmp_path):
    u = Unit(exported("test-stand").rotor, tmp_path)
    try:
        u.initialize()
        u.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=u.h)
        state = u.slave.getFMUstate()
        blob = bytearray(u.slave.serializeFMUstate(state))
        u.slave.freeFMUstate(state)
        blob[len(blob) // 2] ^= 0x40
        with pytest.raises(FMICallException):
            u.slave.deSerializeFMUstate(bytes(blob))
        assert any("checksum does not match" in m for _, _, m in u.log), u.log
        u.slave.doStep(currentCommunicationPoint=u.h, communicationStepSize=u.h)
    finally:
        u.free()
