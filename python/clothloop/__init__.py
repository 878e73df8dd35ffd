"""clothloop: simulated robotic cloth flattening (docs/python.md).

Scene, FlattenEnv, ClothState, Camera, Perception, perceive, plan and load_depth come from the
compiled core (_clothloop); VectorEnv runs several FlattenEnvs in parallel (worker threads or processes).
"""
from ._clothloop import (Camera, ClothState, FlattenEnv, InputError, Perception, Scene, SimulationError,
                         load_depth, perceive, plan)
from .vector import VectorEnv

__all__ = ["Camera", "ClothState", "FlattenEnv", "InputError", "Perception", "Scene", "SimulationError",
           "VectorEnv", "load_depth", "perceive", "plan"]
