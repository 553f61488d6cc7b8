"""A lumped partner for Artery1D written in Python (pythonfmu): the Windkessel FMU's prescribed inlet
pressure p_u and a pure resistance at the outlet, Q_d = p_d / R with the p_d of the last step (the
Windkessel's Q_d = (p_d - P_c) / R_c with P_c = 0). Built into an FMU by tests/python/test_pythonfmu.py,
with scripts/units.py as a project file (the one Python definition of mmHg travels inside the FMU)."""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from units import ML, MMHG


class PyLumped(Fmi2Slave):
    author = "artery-cosim tests"
    description = "Prescribed inlet pressure, resistance outlet (Python, pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.p_sys = 120.0 * MMHG
        self.p_dia = 80.0 * MMHG
        self.t_s = 0.3
        self.t_c = 0.8
        self.R = 1.1 * MMHG / ML  # 1.1 mmHg.s/ml in Pa.s/m3
        self.Q_u = 0.0
        self.p_d = 80.0 * MMHG
        self.p_u = self.inlet(0.0)
        self.Q_d = self.p_d / self.R
        self.V_in = 0.0
        for name in ("p_sys", "p_dia", "t_s", "t_c", "R"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("Q_u", causality=Fmi2Causality.input))
        self.register_variable(Real("p_d", causality=Fmi2Causality.input))
        for name in ("p_u", "Q_d", "V_in"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def inlet(self, t):
        tp = math.fmod(t, self.t_c)
        if tp < self.t_s:
            return self.p_dia + (self.p_sys - self.p_dia) * math.sin(math.pi * tp / self.t_s) ** 2
        return self.p_dia

    def exit_initialization_mode(self):
        self.p_u = self.inlet(0.0)
        self.Q_d = self.p_d / self.R

    def do_step(self, current_time, step_size):
        self.V_in += self.Q_u * step_size
        self.Q_d = self.p_d / self.R
        self.p_u = self.inlet(current_time + step_size)
        return True
