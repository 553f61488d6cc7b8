"""What the FMUs log through fmpy's logger (issue 15, item 4): with logging on, the events that
`logEvents` promises (valve openings and closings, step rejections and Newton trouble, a summary at
fmi2Terminate) at a rate that does not flood; with logging off, nothing."""

import pytest
from fmuutil import FMICallException, Unit
from units import MMHG  # scripts/units.py (on the path: conftest.py)


def events(u):
    return [m for _, cat, m in u.messages if cat == "logEvents"]


def test_circulation_logs_valve_openings_and_closings_and_a_summary():
    u = Unit("Circulation0D", logging_on=True)
    u.start(coupled=False)
    u.step(1e-3, 1600)  # two beats
    u.slave.terminate()
    ev = events(u)
    for valve in ("aortic", "mitral", "tricuspid", "pulmonary"):
        opened = [m for m in ev if m.startswith(f"{valve} valve opened")]
        closed = [m for m in ev if m.startswith(f"{valve} valve closed")]
        assert 1 <= len(opened) <= 3 and 1 <= len(closed) <= 3, (valve, ev)
    assert len(ev) <= 4 * 2 * 3 + 1, f"{len(ev)} messages for two beats"
    assert ev[-1].startswith("summary at t = ") and "valve switchings located, 2.00 beats" in ev[-1], ev[-1]
    u.free()


def test_artery_logs_step_rejections_newton_trouble_and_a_summary():
    u = Unit("Artery1D", logging_on=True)
    u.start(n_cells=40, input_ramp=0.0)
    u.set(p_u=160 * MMHG)  # a jump of 65 mmHg held over a long step: the solver struggles
    with pytest.raises(FMICallException):
        for _ in range(10):
            u.step(0.02)
    ev = events(u)
    assert any("internal step(s) rejected" in m for m in ev), ev
    assert any("Newton iterations (the most so far)" in m for m in ev), ev
    assert len(ev) <= 21, "at most one message a communication step, 20 in all, then one note"
    assert any(cat == "logStatusDiscard" for _, cat, _ in u.messages)
    u.slave.terminate()
    summary = events(u)[-1]
    assert summary.startswith("summary at t = ") and "rejected" in summary and "Newton iterations" in summary, summary
    u.free()


def test_a_quiet_run_logs_only_its_summary():
    u = Unit("Artery1D", logging_on=True)
    u.start(n_cells=40)
    u.step(1e-3, 50)
    assert events(u) == []  # nothing happened: nothing logged
    u.slave.terminate()
    assert len(events(u)) == 1
    u.free()


@pytest.mark.parametrize("model", ["Circulation0D", "Artery1D", "Windkessel"])
def test_with_logging_off_nothing_is_logged(model):
    u = Unit(model, logging_on=False)
    values = {"coupled": False} if model == "Circulation0D" else {"n_cells": 40} if model == "Artery1D" else {}
    u.start(**values)
    u.step(1e-3, 900)
    u.slave.terminate()
    assert u.messages == []
    u.free()


def test_logging_switched_on_later_by_category():
    u = Unit("Circulation0D", logging_on=False)
    u.start(coupled=False)
    u.step(1e-3, 400)
    assert u.messages == []
    u.slave.setDebugLogging(True, ["logEvents"])
    u.step(1e-3, 800)
    assert any("valve" in m for m in events(u))
    u.slave.setDebugLogging(False, ["logEvents"])
    u.messages.clear()
    u.step(1e-3, 800)
    assert events(u) == []
    u.free()
