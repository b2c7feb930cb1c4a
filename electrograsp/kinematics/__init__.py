"""Robot kinematics: URDF models with couplings, batched forward kinematics and Jacobians of the
interaction points and proxy surface, collision geometry for python-fcl."""

from .collision import CollisionModel, DistanceBatch, DistanceSet, Obstacle, obstacle_box, obstacle_from_mesh
from .fk import Kinematics
from .model import InteractionPoint, ProxySurface, RobotModel, load_model
from .urdf import Geometry, Joint, Link, Urdf, parse_urdf, rpy_matrix, transform

__all__ = [
    "CollisionModel",
    "DistanceBatch",
    "DistanceSet",
    "Geometry",
    "InteractionPoint",
    "Joint",
    "Kinematics",
    "Link",
    "Obstacle",
    "ProxySurface",
    "RobotModel",
    "Urdf",
    "load_model",
    "obstacle_box",
    "obstacle_from_mesh",
    "parse_urdf",
    "rpy_matrix",
    "transform",
]
