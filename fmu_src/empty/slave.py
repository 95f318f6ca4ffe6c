"""The benchmark's reference: an empty pythonfmu FMU with the Accelerometer's variables.

Plain pythonfmu (registered variables, its own get/set, no guard): what one
step costs when the model does nothing, so the benchmark can report ratios.
"""
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

from ..accelerometer.definition import ACCELEROMETER

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}


class Empty(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for v in ACCELEROMETER.variables:
            setattr(self, v.name, v.start)
            kw = {"causality": getattr(Fmi2Causality, v.causality)}
            if v.type != "Real" and v.causality != "parameter":
                kw["variability"] = Fmi2Variability.discrete
            if v.causality == "parameter":
                kw["variability"] = Fmi2Variability.tunable if v.tunable else Fmi2Variability.fixed
            self.register_variable(_TYPES[v.type](v.name, **kw))

    def do_step(self, current_time, step_size):
        return True
