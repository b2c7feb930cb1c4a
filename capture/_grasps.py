"""Scripted human grasps for synthetic sessions: contact targets per object and the hand posture (IK).

A grasp is given in the object's frame: target points for some pads (fingertip interaction points),
the palm's orientation (its palmar normal and finger direction), and where the grasp centre should
sit. :func:`grasp_posture` finds the ``human_hand`` joints by bounded least squares (scipy's trust-region
reflective), with a penalty that keeps every pad and phalanx point out of the object (signed distance
from the object's exact closest points and inside test).

The right hand's palm frame: z along the fingers, -y palmar, x towards the thumb (``robots/human_hand``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics

__all__ = ["GRASPS", "GraspSpec", "grasp_posture", "object_for"]

#: Pads sit this far outside the surface at contact (skin compression is not modelled) [m].
CONTACT_CLEARANCE = 0.001
#: Weights of the IK residuals: pad targets, palm axes [per rad, as m], grasp centre, penetration, posture.
W_PAD, W_AXIS, W_CENTRE, W_PENETRATION, W_POSTURE = 1.0, 0.02, 0.2, 5.0, 0.003
#: Extra IK starts: these thumb joints at these fractions of their ranges (every combination).
THUMB_START_JOINTS = ("hh_thumb_cmc_abd_joint", "hh_thumb_cmc_flex_joint")
THUMB_START_FRACTIONS = (0.0, 0.5, 1.0)


@dataclass(frozen=True)
class GraspSpec:
    """A scripted grasp of ``object`` (a name for :func:`electrograsp.objects.named`) standing on the table.

    ``pads`` {interaction point: target (3,) [m], object frame}; ``palm_normal`` and ``finger_direction``
    (3,) unit vectors in the object frame; ``centre (3,)`` the grasp centre's target; ``curl`` flexion
    [rad] of the fingers without a target (they close around, not onto, the object); ``approach (3,)`` the
    direction the hand comes from [object frame]; ``style`` a label (power, precision, two/three-finger).
    """

    object: str
    pads: dict[str, tuple[float, float, float]]
    palm_normal: tuple[float, float, float]
    finger_direction: tuple[float, float, float]
    centre: tuple[float, float, float]
    approach: tuple[float, float, float]
    curl: float = 0.6
    style: str = "power"
    object_kwargs: dict = field(default_factory=dict)


def _on_cylinder(r: float, angle_deg: float, z: float) -> tuple[float, float, float]:
    a = np.radians(angle_deg)
    return (float(r * np.cos(a)), float(r * np.sin(a)), float(z))


def _on_sphere(r: float, azimuth_deg: float, elevation_deg: float, z0: float) -> tuple[float, float, float]:
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return (float(r * np.cos(e) * np.cos(a)), float(r * np.cos(e) * np.sin(a)), float(z0 + r * np.sin(e)))


_NECK_R = 0.014 + CONTACT_CLEARANCE  # spray bottle neck radius 14 mm
_CAN_R = 0.033 + CONTACT_CLEARANCE  # soda can 66 mm
_SPHERE_R = 0.04 + CONTACT_CLEARANCE  # sphere 80 mm (the object library's default), centred at its origin

#: The scripted grasps of the paper's experiments (section VI, Figs. 8 and 10-12), in each object's frame
#: (objects stand on z = 0; the spray bottle's trigger is at +x of its neck).
GRASPS: dict[str, GraspSpec] = {
    # Held by the neck from behind, the index finger on the trigger's front face, thumb around +y.
    "spray_bottle": GraspSpec(
        "spray_bottle",
        pads={"index_tip": (0.039, 0.0, 0.209), "thumb_tip": _on_cylinder(_NECK_R, 80.0, 0.190),
              "middle_tip": _on_cylinder(_NECK_R, -40.0, 0.196)},
        palm_normal=(1.0, 0.0, 0.0), finger_direction=(0.0, -1.0, 0.0), centre=(0.0, 0.0, 0.204),
        approach=(-1.0, -0.3, 0.3), curl=0.9, style="power (index on the trigger)"),
    # Power grasp of the can from the side: fingers around -y, thumb around +y.
    "soda_can": GraspSpec(
        "soda_can",
        pads={"index_tip": _on_cylinder(_CAN_R, -30.0, 0.085), "middle_tip": _on_cylinder(_CAN_R, -40.0, 0.065),
              "ring_tip": _on_cylinder(_CAN_R, -55.0, 0.047), "thumb_tip": _on_cylinder(_CAN_R, 60.0, 0.075)},
        palm_normal=(1.0, 0.0, 0.0), finger_direction=(0.0, -1.0, 0.0), centre=(0.0, 0.0, 0.065),
        approach=(-1.0, -0.2, 0.2), curl=1.0, style="power"),
    # Precision grasps of the sphere from above (Fig. 8): thumb against index, or against index and middle.
    "sphere_two_finger": GraspSpec(
        "sphere",
        pads={"thumb_tip": _on_sphere(_SPHERE_R, 90.0, 10.0, 0.0),
              "index_tip": _on_sphere(_SPHERE_R, -90.0, 10.0, 0.0)},
        palm_normal=(0.0, 0.0, -1.0), finger_direction=(1.0, 0.0, 0.0), centre=(0.0, 0.0, 0.01),
        approach=(0.0, 0.0, 1.0), curl=1.2, style="two-finger precision"),
    "sphere_three_finger": GraspSpec(
        "sphere",
        pads={"thumb_tip": _on_sphere(_SPHERE_R, 90.0, 15.0, 0.0), "index_tip": _on_sphere(_SPHERE_R, -40.0, 15.0, 0.0),
              "middle_tip": _on_sphere(_SPHERE_R, -120.0, 15.0, 0.0)},
        palm_normal=(0.0, 0.0, -1.0), finger_direction=(1.0, 0.0, 0.0), centre=(0.0, 0.0, 0.015),
        approach=(0.0, 0.0, 1.0), curl=1.2, style="three-finger precision"),
}


def object_for(spec: GraspSpec) -> tuple[trimesh.Trimesh, np.ndarray]:
    """The object's mesh (object frame) and ``world_from_object (4, 4)`` standing on the table (z = 0)."""
    from electrograsp.objects import named

    mesh = named(spec.object, **spec.object_kwargs)
    pose = np.eye(4)
    pose[2, 3] = -float(mesh.bounds[0, 2])  # resting on the table
    return mesh, pose


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def grasp_posture(spec: GraspSpec, hand_length: float, *, world_from_object: np.ndarray | None = None,
                  field=None) -> tuple[np.ndarray, dict]:
    """Joints (26,) of ``human_hand`` at ``hand_length`` [m] holding the object as ``spec`` says, in the
    world frame (``world_from_object``, default: the object standing on the table), and a report (pad
    errors [m], worst penetration [m], cost). ``field`` a charged object for the signed distance (default:
    charged here, cached)."""
    from scipy.optimize import least_squares

    from electrograsp.electrostatics import charge

    mesh, pose0 = object_for(spec)
    pose = pose0 if world_from_object is None else np.asarray(world_from_object, dtype=float)
    obj = field if field is not None else charge(mesh)
    model = robots.load("human_hand", hand_length=hand_length)
    kin = Kinematics(model)
    pad_idx = np.array([model.point_index(p) for p in spec.pads])
    targets = np.array(list(spec.pads.values()), dtype=float)
    rot, trans = pose[:3, :3], pose[:3, 3]
    inv = np.linalg.inv(pose)
    n_obj, f_obj = _unit(spec.palm_normal), _unit(spec.finger_direction)
    if abs(n_obj @ f_obj) > 1e-6:
        raise InvalidInputError(f"grasp {spec.object}: palm_normal and finger_direction must be orthogonal")
    palm = model.link_index("hh_palm")
    gc = model.config["grasp_center"]
    gc_link, gc_off = model.link_index(gc["link"]), np.asarray(gc["offset"], dtype=float)
    free = [i for i, p in enumerate(model.points) if p.name not in spec.pads]
    hand_cols = np.array([j for j, name in enumerate(model.actuated) if not name.startswith("hh_wrist")])
    rest = model.home.copy()
    flex = [j for j in hand_cols if model.actuated[j].endswith(("_mcp_joint", "_pip_joint", "_dip_joint"))]
    rest[flex] = np.clip(spec.curl * 0.5, model.lower[flex], model.upper[flex])

    def residual(q: np.ndarray) -> np.ndarray:
        poses = kin.link_poses(q)[0]
        pts = kin.points(q)[0] @ inv[:3, :3].T + inv[:3, 3]  # object frame
        r_pad = W_PAD * (pts[pad_idx] - targets).ravel()
        pr = inv[:3, :3] @ poses[palm, :3, :3]
        r_axis = W_AXIS * np.r_[-pr[:, 1] - n_obj, pr[:, 2] - f_obj]
        centre = inv[:3, :3] @ (poses[gc_link, :3, :3] @ gc_off + poses[gc_link, :3, 3]) + inv[:3, 3]
        r_centre = W_CENTRE * (centre - np.asarray(spec.centre))
        closest, _, dist = obj.closest(pts)
        inside = obj.inside(pts)
        sd = np.where(inside, -dist, dist)
        r_pen = W_PENETRATION * np.maximum(0.0, CONTACT_CLEARANCE - sd)
        r_post = W_POSTURE * (q[hand_cols] - rest[hand_cols])
        return np.r_[r_pad, r_axis, r_centre, r_pen, r_post]

    # Start: the wrist placed so the grasp centre sits at its target with the palm axes as asked.
    q0 = rest.copy()
    want = np.eye(3)
    want[:, 1] = -(rot @ n_obj)
    want[:, 2] = rot @ f_obj
    want[:, 0] = np.cross(want[:, 1], want[:, 2])
    b = np.arcsin(np.clip(-want[2, 0], -1, 1))
    q0[3:6] = [np.arctan2(want[1, 0], want[0, 0]), b, np.arctan2(want[2, 1], want[2, 2])]
    q0[:3] = 0.0
    centre_world = rot @ np.asarray(spec.centre) + trans
    cur = kin.link_poses(q0)[0, gc_link]
    q0[:3] = centre_world - (cur[:3, :3] @ gc_off + cur[:3, 3])
    lo, hi = model.lower.copy(), model.upper.copy()
    # The rest posture, then the thumb's base joints set across their ranges: from the rest posture alone the
    # thumb can end on the wrong side of the object (the spray bottle's: at the fingers' side of the neck,
    # 3 cm from its target). The lowest cost wins.
    thumb = [model.actuated.index(n) for n in THUMB_START_JOINTS]
    starts = [q0]
    for fracs in np.array(np.meshgrid(*[THUMB_START_FRACTIONS] * len(thumb))).reshape(len(thumb), -1).T:
        qs = q0.copy()
        qs[thumb] = lo[thumb] + fracs * (hi[thumb] - lo[thumb])
        starts.append(qs)
    sol = None
    for qs in starts:
        cand = least_squares(residual, np.clip(qs, lo, hi), bounds=(lo, hi), x_scale="jac", max_nfev=400)
        if sol is None or cand.cost < sol.cost:
            sol = cand
    q = sol.x
    pts = kin.points(q)[0] @ inv[:3, :3].T + inv[:3, 3]
    _, _, dist = obj.closest(pts)
    sd = np.where(obj.inside(pts), -dist, dist)
    report = {"pad_error_m": {p: float(np.linalg.norm(pts[i] - t)) for p, i, t in zip(spec.pads, pad_idx, targets,
                                                                                      strict=True)},
              "worst_penetration_m": float(max(0.0, -sd.min())), "pads_distance_m": sd[pad_idx].tolist(),
              "free_points_min_distance_m": float(sd[free].min()), "cost": float(sol.cost), "status": int(sol.status)}
    return q, report
