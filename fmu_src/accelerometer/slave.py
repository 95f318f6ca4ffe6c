"""The pythonfmu class of Accelerometer.fmu: the definition and the equations, joined."""
from ..common.slave import ModelSlave
from .definition import ACCELEROMETER
from .model import AccelerometerModel


class Accelerometer(ModelSlave):
    definition = ACCELEROMETER
    model_type = AccelerometerModel
