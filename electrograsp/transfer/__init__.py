"""Grasp transfer: a demonstration encoded in the object's electrostatic spaces, re-planned for a robot.

- :mod:`.encode` electric coordinates and coverage of a motion; :mod:`.correspondence` which robot point
  takes which human point's targets; :mod:`.profiles` named weight profiles (grasp styles);
  :mod:`.plan` the transfer itself (AICO, ruckig); :mod:`.placement` where the robot's base stands;
  :mod:`.scene` the table and obstacles as the planner sees them; :mod:`.baselines` joint-to-joint and
  fingertip-position mappings (the paper's section II-B), the latter also the naive initialisation;
  :mod:`.approach` how a planned grasp is executed (pre-shape, collision-free reach to a pre-grasp, straight
  approach along the palm normal, closing to just short of the object); :mod:`.grasp_pose` the grasp posture
  solved on its own (bounded least squares over the last slice's tasks), which AICO's motion is blended into;
  :mod:`.squeeze` the task that the touching fingers close into the object, not along it.

The core takes a :class:`Demonstration` (times, human joints, object pose); ``capture.session`` sessions
convert to one with ``capture.session.Session.demonstration()``.
"""

from ._joints import arm_joints, hand_joints
from .approach import ApproachParams, Execution, execute_grasp
from .baselines import JOINT_MAPS, closing_direction, fingertip_mapping, joint_mapping
from .closing import grasp_closing, resting_tips
from .correspondence import PointPair, palm_pair, point_pairs
from .encode import Encoding, encode, resample, standing_frame
from .grasp_pose import GraspPose, GraspPoseParams, solve_grasp_pose
from .placement import BasePlacement, place_base
from .plan import (
    Demonstration,
    TransferPlan,
    demonstrated_closing,
    encode_demonstration,
    executed_trajectory,
    load_plan,
    plan_transfer,
    rigid_links,
)
from .profiles import PROFILES, TransferProfile, profile
from .squeeze import SqueezeMap

__all__ = ["JOINT_MAPS", "PROFILES", "ApproachParams", "BasePlacement", "Demonstration", "Encoding", "Execution",
           "GraspPose", "GraspPoseParams", "PointPair", "SqueezeMap", "TransferPlan", "TransferProfile", "arm_joints",
           "closing_direction", "demonstrated_closing", "encode", "encode_demonstration", "execute_grasp",
           "executed_trajectory", "fingertip_mapping", "grasp_closing", "hand_joints", "joint_mapping", "load_plan",
           "palm_pair", "place_base", "plan_transfer", "point_pairs", "profile", "resample", "resting_tips",
           "rigid_links", "solve_grasp_pose", "standing_frame"]
