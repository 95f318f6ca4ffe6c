"""The pythonfmu class of ArduinoADC.fmu: the definition and the equations, joined."""
from ..common.slave import ModelSlave
from .definition import ADC
from .model import ADCModel


class ArduinoADC(ModelSlave):
    definition = ADC
    model_type = ADCModel
