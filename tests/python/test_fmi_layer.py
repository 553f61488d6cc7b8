"""The FMI 2.0 contract of every FMU of the project, exercised through fmpy on the real binaries."""

import math
import subprocess
import sys
import textwrap

import pytest
from fmpy.fmi2 import fmi2Error, fmi2LastSuccessfulTime
from fmpy.validation import validate_fmu
from fmuutil import FMU_DIR, ROOT, FMICallException, Unit, description, fmu_path

FMUS = ["Circulation0D", "Artery1D", "Windkessel", "Network1D"]
# The communication step each test uses, and a step count that stays short on a small grid.
SMALL = {"Circulation0D": {}, "Artery1D": {"n_cells": 40}, "Windkessel": {}, "Network1D": {}}
H = 1e-3


def outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


@pytest.fixture(params=FMUS)
def model(request):
    return request.param


def test_all_fmus_are_built():
    missing = [m for m in FMUS if not (FMU_DIR / f"{m}.fmu").exists()]
    assert not missing, f"not built (scripts/build-fmus.sh): {missing}"


def test_validate_fmu_reports_no_problems(model):
    problems = validate_fmu(fmu_path(model))
    assert problems == []


def test_a_call_in_the_wrong_state_is_an_error_not_a_crash(model):
    u = Unit(model)
    # doStep before initialisation
    with pytest.raises(FMICallException) as e:
        u.slave.doStep(0.0, H)
    assert e.value.status == fmi2Error
    assert "Illegal call sequence" in u.log_text()
    # after an fmi2Error the instance is in state Error (FMI 2.0): fmi2Reset brings it back
    u.slave.reset()
    # getReal in Instantiated is not allowed by FMI 2.0
    with pytest.raises(FMICallException):
        u.slave.getReal([0])
    u.slave.reset()
    # exitInitializationMode before enter
    with pytest.raises(FMICallException):
        u.slave.exitInitializationMode()
    u.slave.reset()
    u.start(**SMALL[model])
    u.step(H, 3)
    assert all(math.isfinite(x) for x in u.get(*outputs(u.md)))
    # setupExperiment after initialisation is illegal too
    with pytest.raises(FMICallException):
        u.slave.setupExperiment(startTime=0.0)
    u.free()


def test_wrong_guid_is_refused(model):
    with pytest.raises(Exception, match="Failed to instantiate"):
        Unit(model, guid="{00000000-0000-0000-0000-000000000000}")


def test_step_arguments_are_checked(model):
    u = Unit(model)
    u.start(**SMALL[model])
    for h in (0.0, -1e-3, float("nan")):
        with pytest.raises(FMICallException):
            u.slave.doStep(0.0, h)
        u.slave.reset()
        u.start(**SMALL[model])
    assert "communicationStepSize must be positive and finite, was NaN" in u.log_text()
    with pytest.raises(FMICallException):
        u.slave.doStep(0.5, H)  # not the current communication point
    assert "expected currentCommunicationPoint = 0" in u.log_text()
    u.slave.reset()
    u.start(**SMALL[model])
    # a point within round-off of the expected one is accepted
    u.slave.doStep(1e-15, H)
    u.free()


def test_stop_time_is_respected(model):
    u = Unit(model)
    u.start(stop_time=2 * H, **SMALL[model])
    u.step(H, 2)
    with pytest.raises(FMICallException):
        u.step(H)
    assert "stopTime" in u.log_text()
    u.free()


def test_nan_input_is_refused_with_its_name(model):
    md = description(fmu_path(model))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    if not inputs:
        pytest.skip("no inputs")
    u = Unit(model)
    u.start(**SMALL[model])
    before = u.get(inputs[0])
    with pytest.raises(FMICallException):
        u.set(**{inputs[0]: float("nan")})
    assert f"value of {inputs[0]} is NaN" in u.log_text()
    assert u.get(inputs[0]) == before  # nothing was set; the getters still answer, for diagnosis
    u.free()


def test_after_an_error_the_instance_is_in_state_error(model):
    u = Unit(model)
    u.start(**SMALL[model])
    u.step(H)
    saved = u.slave.getFMUstate()
    with pytest.raises(FMICallException):
        u.slave.doStep(0.5, H)  # a bad argument: fmi2Error
    # FMI 2.0: only reset, free, the FMU-state functions, the getters and the status queries now
    for call, name in (
        (lambda: u.slave.doStep(H, H), "fmi2DoStep"),
        (lambda: u.slave.setReal([0], [1.0]), "fmi2SetReal"),
        (lambda: u.slave.terminate(), "fmi2Terminate"),
        (lambda: u.slave.setupExperiment(startTime=0.0), "fmi2SetupExperiment"),
    ):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == fmi2Error
        assert f"{name}: Illegal call sequence: the instance is in state Error" in u.log_text()
    assert all(math.isfinite(x) for x in u.get(*outputs(u.md)))  # for diagnosis
    assert u.slave.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(H)
    # a state saved before the error: back to StepComplete at t = H
    u.slave.setFMUstate(saved)
    u.slave.doStep(H, H)
    u.slave.freeFMUstate(saved)
    with pytest.raises(FMICallException):
        u.slave.doStep(0.5, H)
    u.slave.reset()
    u.start(**SMALL[model])
    u.step(H, 2)
    u.free()


def test_fixed_parameter_cannot_change_after_initialisation(model):
    md = description(fmu_path(model))
    fixed = [v for v in md.modelVariables if v.causality == "parameter" and v.variability == "fixed" and v.type == "Real"]
    u = Unit(model)
    u.start(**SMALL[model])
    with pytest.raises(FMICallException):
        u.set(**{fixed[0].name: float(fixed[0].start)})
    assert f"variable {fixed[0].name} (fixed parameter) cannot be set in state StepComplete" in u.log_text()
    u.free()


def run_outputs(u, n):
    names = outputs(u.md)
    rows = []
    for _ in range(n):
        u.step(H)
        rows.append(u.get(*names))
    return rows


def test_get_set_fmu_state_round_trip(model):
    u = Unit(model)
    u.start(**SMALL[model])
    u.step(H, 20)
    cs = u.md.coSimulation
    # an input derivative pending when the state is taken is part of it (FMUs that take them)
    if cs.canInterpolateInputs:
        inp = next(v for v in u.md.modelVariables if v.causality == "input")
        u.slave.setRealInputDerivatives([inp.valueReference], [1], [1e-3 * float(inp.start or 1.0)])
    state = u.slave.getFMUstate()
    t = u.time
    out_vrs = [u.vr(n) for n in outputs(u.md)]

    def derivatives():
        return [u.slave.getRealOutputDerivatives(out_vrs, [1] * len(out_vrs))] if cs.maxOutputDerivativeOrder >= 1 else []

    first = run_outputs(u, 15) + derivatives()
    u.slave.setFMUstate(state)
    u.time = t
    again = run_outputs(u, 15) + derivatives()
    assert first == again  # bit for bit
    u.slave.freeFMUstate(state)
    u.free()


def test_serialized_state_restores_in_a_fresh_process(model, tmp_path):
    u = Unit(model)
    u.start(**SMALL[model])
    u.step(H, 20)
    state = u.slave.getFMUstate()
    data = u.slave.serializeFMUstate(state)
    (tmp_path / "state.bin").write_bytes(bytes(data))
    t = u.time
    expected = run_outputs(u, 10)
    script = textwrap.dedent(f"""
        import sys, json
        sys.path.insert(0, {str(ROOT / "tests" / "python")!r})
        from fmuutil import Unit
        u = Unit({model!r}, name="restored")
        data = open({str(tmp_path / "state.bin")!r}, 'rb').read()
        s = u.slave.deSerializeFMUstate(data)
        u.slave.setFMUstate(s)
        u.time = {t!r}
        names = [v.name for v in u.md.modelVariables if v.causality == 'output']
        rows = []
        for _ in range(10):
            u.step({H!r})
            rows.append(u.get(*names))
        print(json.dumps(rows))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    import json

    assert json.loads(out.stdout.strip().splitlines()[-1]) == expected
    u.free()


def test_corrupt_serialized_state_is_refused(model):
    u = Unit(model)
    u.start(**SMALL[model])
    data = bytearray(u.slave.serializeFMUstate(u.slave.getFMUstate()))
    for bad, why in (
        (data[:10], "truncated"),
        (b"not a state at all", "bad magic"),
        (data[:8] + b"\x09\x00\x00\x00" + data[12:], "format version"),
    ):
        with pytest.raises(FMICallException):
            u.slave.deSerializeFMUstate(bytes(bad))
    assert "bad magic" in u.log_text() and "format version 9" in u.log_text()
    # one byte flipped anywhere after the header: the CRC-32 checksum refuses it
    for pos in (20, 40, len(data) // 2, len(data) - 10, len(data) - 1):
        bad = bytearray(data)
        bad[pos] ^= 0x10
        with pytest.raises(FMICallException):
            u.slave.deSerializeFMUstate(bytes(bad))
        assert u.log_text().count("CRC-32 checksum") == 1, pos
        u.messages.clear()
    u.free()


def test_two_instances_do_not_disturb_each_other(model):
    a, b = Unit(model, name="a"), Unit(model, name="b")
    a.start(**SMALL[model])
    b.start(**SMALL[model])
    rows_a, rows_b = [], []
    for i in range(20):
        a.step(H)
        rows_a.append(a.get(*outputs(a.md)))
        if i % 2 == 0:  # b runs at a different pace
            b.step(H, 2)
            rows_b.append(b.get(*outputs(b.md)))
    solo = Unit(model, name="solo")
    solo.start(**SMALL[model])
    assert run_outputs(solo, 20) == rows_a
    solo2 = Unit(model, name="solo2")
    solo2.start(**SMALL[model])
    ref_b = []
    for _ in range(10):
        solo2.step(H, 2)
        ref_b.append(solo2.get(*outputs(solo2.md)))
    assert ref_b == rows_b
    for x in (a, b, solo, solo2):
        x.free()


def test_reset_gives_the_same_run_again(model):
    u = Unit(model)
    u.start(**SMALL[model])
    first = run_outputs(u, 10)
    u.slave.reset()
    u.start(**SMALL[model])
    assert run_outputs(u, 10) == first
    u.free()


def test_unknown_value_reference_and_log_category(model):
    u = Unit(model)
    u.start(**SMALL[model])
    with pytest.raises(FMICallException):
        u.slave.getReal([987654])
    assert "unknown Real value reference 987654" in u.log_text()
    # a '%' in a message reaches the logger as text (messages are passed as "%s" + text)
    with pytest.raises(FMICallException):
        u.slave.setDebugLogging(True, ["100%s%n"])
    assert 'unknown log category "100%s%n"' in u.log_text()
    u.slave.setDebugLogging(True, ["logEvents"])
    u.free()
