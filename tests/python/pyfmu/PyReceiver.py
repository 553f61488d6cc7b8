"""Integer and Boolean inputs for the master's connection test (tests/python/test_pythonfmu.py): at each
step it copies them to outputs and adds the Integer input up."""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Integer, Real


class PyReceiver(Fmi2Slave):
    author = "artery-cosim tests"
    description = "Takes an Integer and a Boolean input (Python, pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n = -1
        self.flag = False
        self.n_seen = -1
        self.flag_seen = False
        self.total = 0.0
        self.register_variable(Integer("n", causality=Fmi2Causality.input))
        self.register_variable(Boolean("flag", causality=Fmi2Causality.input))
        self.register_variable(Integer("n_seen", causality=Fmi2Causality.output))
        self.register_variable(Boolean("flag_seen", causality=Fmi2Causality.output))
        self.register_variable(Real("total", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.n_seen = self.n
        self.flag_seen = self.flag

    def do_step(self, current_time, step_size):
        self.n_seen = self.n
        self.flag_seen = self.flag
        self.total += self.n
        return True
