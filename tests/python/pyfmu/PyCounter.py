"""Integer and Boolean outputs for the master's connection test (tests/python/test_pythonfmu.py):
`count` goes up by `increment` every step, `even` says whether it is even."""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer


class PyCounter(Fmi2Slave):
    author = "artery-cosim tests"
    description = "A counter with an Integer and a Boolean output (Python, pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.increment = 1
        self.count = 0
        self.even = True
        self.register_variable(Integer("increment", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Integer("count", causality=Fmi2Causality.output))
        self.register_variable(Boolean("even", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.count += self.increment
        self.even = self.count % 2 == 0
        return True
