"""The pythonfmu class of GravitySource.fmu: the definition and the equations, joined."""
from ..common.slave import ModelSlave
from .definition import GRAVITY
from .model import GravityModel


class GravitySource(ModelSlave):
    definition = GRAVITY
    model_type = GravityModel
