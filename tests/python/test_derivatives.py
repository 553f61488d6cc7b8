"""Input and output derivatives of every FMU through fmpy on the real binaries (issue 9, item 2):
fmi2SetRealInputDerivatives makes an input follow u + u' s over the next step, and
fmi2GetRealOutputDerivatives gives dy/dt at the FMU's current time."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import fmi2Error
from fmuutil import FMICallException, Unit, fmu_path
from units import MMHG

ML = 1e-6
FMUS = ["Circulation0D", "Artery1D", "Windkessel"]
SMALL = {"Circulation0D": {}, "Artery1D": {"n_cells": 40, "input_ramp": 0.0}, "Windkessel": {}}
# input lines (name, value at the line's start, slope) and the communication step of each FMU
LINES = {
    "Circulation0D": [("Q_u", 80 * ML, 100 * ML), ("p_d", 95 * MMHG, 500 * MMHG)],
    "Artery1D": [("p_u", 95 * MMHG, 400 * MMHG), ("Q_d", 0.0, 1000 * ML)],
    "Windkessel": [("Q_u", 50 * ML, -100 * ML), ("p_d", 85 * MMHG, 300 * MMHG)],
}
DT = {"Circulation0D": 1e-4, "Artery1D": 1e-4, "Windkessel": 1e-4}


@pytest.fixture(params=FMUS)
def model(request):
    return request.param


def outputs(u):
    return [v.name for v in u.md.modelVariables if v.causality == "output"]


def test_the_model_descriptions_declare_first_order_derivatives(model):
    cs = read_model_description(fmu_path(model)).coSimulation
    assert cs.canInterpolateInputs and cs.maxOutputDerivativeOrder == 1


def started(model):
    u = Unit(model, logging_on=True)
    u.start(**SMALL[model])
    u.step(DT[model], 20)  # a little history (Artery1D: BDF2 from here)
    return u


def test_an_extrapolated_step_follows_the_input_line(model):
    """One step of 50 DT with the inputs' values and derivatives set, against 50 steps of DT with the
    inputs held at the line's value (the midpoint of each short step for the lumped units, whose
    integrators see the input at every stage; the end for Artery1D, whose implicit internal steps
    apply the inputs at their end, so the two are the same internal steps). The long step with the
    inputs held instead is far off, so the comparison can fail. Tolerances: the measured difference
    times 10-20 (Circulation0D 6e-7: RK4 with the inputs at the stage times against the midpoint
    value; Artery1D 6e-11: the rounding of the internal times; Windkessel 3e-9: both exact, bar the
    midpoint rule). The Windkessel's Q_d is left out: it uses the last held p_d, a midpoint here."""
    k, dt = 50, DT[model]
    h = k * dt
    names = [n for n in outputs(Unit(model)) if (model, n) != ("Windkessel", "Q_d")]
    frac = 1.0 if model == "Artery1D" else 0.5
    ref = started(model)
    for j in range(k):
        ref.set(**{n: u0 + du * (j + frac) * dt for n, u0, du in LINES[model]})
        ref.step(dt)
    reference = np.array(ref.get(*names))

    def long(with_derivatives):
        u = started(model)
        u.set(**{n: u0 for n, u0, _ in LINES[model]})
        if with_derivatives:
            u.slave.setRealInputDerivatives([u.vr(n) for n, _, _ in LINES[model]], [1, 1], [du for _, _, du in LINES[model]])
        u.step(h)
        if with_derivatives:
            # the inputs hold their values at the end of the step
            for n, u0, du in LINES[model]:
                assert u.get(n) == pytest.approx(u0 + du * h, rel=1e-15)
        return np.array(u.get(*names))

    scale = np.maximum(np.abs(reference), 1e-9)
    err = np.max(np.abs(long(True) - reference) / scale)
    err_held = np.max(np.abs(long(False) - reference) / scale)
    print(f"{model}: extrapolated step {err:.2e}, held {err_held:.2e}")
    assert err < {"Circulation0D": 1e-5, "Artery1D": 1e-9, "Windkessel": 1e-8}[model]
    assert err_held > 100 * err


def test_output_derivatives_match_a_centred_difference(model):
    """With the inputs kept on their lines (values and derivatives set before every step), the output
    derivatives at t against (y(t + DT) - y(t - DT)) / 2 DT. Within 1 % of each derivative's size (the
    BDF2 derivative of Artery1D: ~ DT^2 y''', measured 3.5e-3; the lumped units' derivatives are
    exact, the difference's own truncation DT^2 y'''/6 measured 6e-6 and 8e-7)."""
    u = started(model)
    dt = DT[model]
    names = outputs(u)
    vrs = [u.vr(n) for n in names]

    def step_on_lines():
        u.set(**{n: u0 + du * (u.time - 20 * dt) for n, u0, du in LINES[model]})
        u.slave.setRealInputDerivatives([u.vr(n) for n, _, _ in LINES[model]], [1, 1], [du for _, _, du in LINES[model]])
        u.step(dt)

    for _ in range(200):
        step_on_lines()
    before = np.array(u.get(*names))
    step_on_lines()
    der = np.array(u.slave.getRealOutputDerivatives(vrs, [1] * len(vrs)))
    step_on_lines()
    fd = (np.array(u.get(*names)) - before) / (2 * dt)
    scale = np.maximum(np.maximum(np.abs(der), np.abs(fd)), 1e-12)
    worst = np.max(np.abs(der - fd) / scale)
    print(f"{model}: output derivatives vs centred difference {worst:.2e}")
    assert worst < 1e-2, dict(zip(names, zip(der, fd)))


@pytest.fixture
def fmpy_derivative_buffers(monkeypatch):
    """fmpy 0.3.32 allocates the derivative buffer of the continuous inputs with 9 elements whatever
    their number (simulation.Input.__init__: `derivatives=(value_type * 9)()`), so its
    `derivatives[:] = d` raises "Can only assign sequence of same size" unless an FMU has exactly 9
    Real inputs. Size the buffers to the inputs (the values fmpy computes are unchanged)."""
    from fmpy import simulation

    original = simulation.Input.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.continuous = [c._replace(derivatives=(type(c.values)._type_ * len(c.vrs))()) for c in self.continuous]

    monkeypatch.setattr(simulation.Input, "__init__", init)


def test_simulate_fmu_sets_input_derivatives_when_asked(model, fmpy_derivative_buffers):
    """fmpy only calls fmi2SetRealInputDerivatives with set_input_derivatives=True: the run with them
    is finite, and differs from the run without them (fmpy then holds the table's value over each
    step)."""
    t = np.linspace(0.0, 0.02, 3)
    cols = [(n, u0 + du * t) for n, u0, du in LINES[model]]
    signal = np.array(list(zip(t, *[c for _, c in cols])), dtype=[("time", float)] + [(n, float) for n, _ in cols])
    start = dict(SMALL[model], **{n: float(c[0]) for n, c in cols})

    def run(der):
        return simulate_fmu(
            fmu_path(model),
            start_values=start,
            input=signal,
            stop_time=0.02,
            step_size=1e-3,
            output_interval=1e-3,
            set_input_derivatives=der,
        )

    with_der, held = run(True), run(False)
    names = [n for n in with_der.dtype.names if n != "time"]
    assert all(np.all(np.isfinite(with_der[n])) for n in names)
    assert any(np.max(np.abs(with_der[n] - held[n])) > 1e-6 * np.max(np.abs(held[n])) for n in names)


def test_state_restore_with_a_pending_derivative_continues_bit_for_bit(model):
    u = started(model)
    name, u0, du = LINES[model][0]
    u.set(**{name: u0})
    u.slave.setRealInputDerivatives([u.vr(name)], [1], [du])
    state = u.slave.getFMUstate()
    t = u.time
    names = outputs(u)
    vrs = [u.vr(n) for n in names]

    def run():
        rows = []
        for _ in range(5):
            u.step(DT[model])
            rows.append(u.get(*names) + u.slave.getRealOutputDerivatives(vrs, [1] * len(vrs)) + [u.get(name)])
        return rows

    first = run()
    u.slave.setFMUstate(state)
    u.time = t
    assert run() == first
    data = u.slave.serializeFMUstate(state)
    v = Unit(model, name="restored")
    v.slave.setFMUstate(v.slave.deSerializeFMUstate(data))
    v.time = t
    u, keep = v, u
    assert run() == first
    keep.slave.freeFMUstate(state)
    keep.free()
    v.free()


def test_wrong_variables_orders_and_values_are_refused_by_name(model):
    u = started(model)
    inp = next(v.name for v in u.md.modelVariables if v.causality == "input")
    out = next(v.name for v in u.md.modelVariables if v.causality == "output")
    par = next(v.name for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Real")
    cases = [
        (lambda: u.slave.setRealInputDerivatives([u.vr(out)], [1], [1.0]), f"variable {out} is a continuous output"),
        (lambda: u.slave.setRealInputDerivatives([u.vr(par)], [1], [1.0]), f"variable {par} is a fixed parameter"),
        (lambda: u.slave.setRealInputDerivatives([u.vr(inp)], [0], [1.0]), f"order 0 of the derivative of {inp}"),
        (lambda: u.slave.setRealInputDerivatives([u.vr(inp)], [1], [math.nan]), f"derivative of {inp} is NaN"),
        (lambda: u.slave.getRealOutputDerivatives([u.vr(inp)], [1]), f"variable {inp} is a continuous input"),
        (lambda: u.slave.getRealOutputDerivatives([u.vr(out)], [2]), "maxOutputDerivativeOrder is 1"),
    ]
    for call, text in cases:
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == fmi2Error
        assert text in u.log_text()
        u.slave.reset()
        u.start(**SMALL[model])
    # an order above 1 is ignored with a warning
    u.slave.setRealInputDerivatives([u.vr(inp)], [2], [1.0])
    assert "only first-order input derivatives are used" in u.log_text()
    u.slave.terminate()
    with pytest.raises(FMICallException):
        u.slave.setRealInputDerivatives([u.vr(inp)], [1], [1.0])
    assert "fmi2SetRealInputDerivatives: Illegal call sequence: the instance is in state Terminated" in u.log_text()
    u.free()
