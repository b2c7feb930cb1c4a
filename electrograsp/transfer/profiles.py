"""Named weight profiles of the transfer: which targets, how strongly, when (a grasp "style").

The weight of a per-step target grows along the motion, rho_t = rho * (floor + (1 - floor) (t / T)^ramp):
the reach follows the demonstration loosely and the grasp closely. A profile also picks the interaction
points that carry targets (``kinds``), the (u, v) form, the coverage's part weights, and the final-step
force-closure and collision tasks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..errors import InvalidInputError

__all__ = ["PROFILES", "TransferProfile", "profile"]


@dataclass(frozen=True)
class TransferProfile:
    """Weights and tasks of one transfer style."""

    name: str = "paper"  # the profile's name
    description: str = ("per-step potential, (u, v) and coverage targets of the fingertips, the palm's (u, v), "
                        "collision, limits")
    kinds: tuple[str, ...] = ("tip",)  # interaction points with targets: tip, pip, ...
    T: int = 100  # AICO steps over the demonstration
    potential: float = 3e3  # rho of the potential targets [1/V^2] at the last step
    uv: float = 30.0  # rho of the (u, v) targets [1/rad^2] at the last step
    coverage: float = 1e3  # rho of the coverage target at the last step
    ramp: float = 3.0  # exponent of the weights' growth along the motion
    floor: float = 0.02  # fraction of each weight at the start
    uv_final_only: bool = False  # precision style: (u, v) only at the last step, with the weight the per-step
    #   schedule would spread over the motion (uv x the schedule's sum, about 11 x uv at T = 40)
    palm_uv: float = 3.0  # rho of the palm centre's (u, v) target [1/rad^2] at the last step (0: none): the side of
    #   the object the palm faces and how it turns about it, which the fingertips' targets leave nearly free (the
    #   paper also tracks the wrist). A tenth of uv: the fingertips' targets come first
    coverage_parts: dict[str, float] | None = None  # weights of the robot's proxy parts (None: all 1)
    coverage_scale: float = 1.0  # target = human coverage x this (the robot's proxy is not the human's)
    collision: float = 1e-2  # rho of the reciprocal-distance collision hinge, every step
    safe_distance: float = 0.02  # [m] hinge distance of the arm and palm to the object and obstacles
    finger_safe_distance: float = 0.01  # [m] hinge distance of the fingers to obstacles, and to the object early on
    finger_free_after: float = 0.85  # fraction of the motion after which the fingers may touch the object
    force_closure: float = 0.0  # rho of the final-step force-closure task (0: none)
    force_closure_target: float = 0.05  # smooth quality asked for
    mu: float = 0.5  # friction of the force-closure task
    squeeze: float = 0.0  # rho of the grasp posture's squeeze hinge (:class:`.squeeze.SqueezeMap`: each touching
    #   fingertip's closing motion within 45 deg of straight into the object); 0: none
    limits: float = 1e4  # rho of the joint-limit hinge
    prior: float = 1e3  # W = prior x I (kinematic AICO): smoothness of the motion against the targets
    max_iterations: int = 60  # AICO sweeps at most
    extra: dict = field(default_factory=dict)  # free-form notes kept with results

    def __post_init__(self) -> None:
        if self.T < 2:
            raise InvalidInputError(f"TransferProfile.T must be >= 2, got {self.T}")
        for name in ("potential", "uv", "palm_uv", "coverage", "collision", "force_closure", "squeeze", "limits",
                     "floor"):
            if getattr(self, name) < 0:
                raise InvalidInputError(f"TransferProfile.{name} must be >= 0")
        if not self.prior > 0 or not 0 <= self.floor <= 1:
            raise InvalidInputError("TransferProfile needs prior > 0 and 0 <= floor <= 1")


PROFILES: dict[str, TransferProfile] = {
    "paper": TransferProfile(),
    "precision": TransferProfile(
        name="precision", uv_final_only=True, force_closure=1e2,
        description="(u, v) targets only at the last step (a precision grasp), plus force closure"),
    # The force-closure task and the stronger collision hinge pull the fingertips off the demonstrated (u, v):
    # twice the paper's uv weight holds them near it (SDH around the obstacle, perturbed poses 0-19: median
    # (u, v) error 0.117 -> 0.080 rad, 13 -> 15 grasps held; 150 starts to cost grasps again, 7 of poses 0-9).
    # Force closure asks for contacts that can resist any wrench; the squeeze, that the closing fingers press on
    # them rather than slide (SDH around the obstacle, perturbed poses 0-19, held: 14 of 20 without it; squeeze 1:
    # 15, 3: 17, 10: 10; median (u, v) error 0.09 rad at 3).
    "stable": TransferProfile(
        name="stable", force_closure=1e2, collision=1e-1, safe_distance=0.03, uv=60.0, squeeze=3.0,
        description="around obstacles: force closure at the last step, the touching fingers closing into the "
                    "object, stronger collision avoidance, twice the (u, v) weight"),
    "two_finger": TransferProfile(
        name="two_finger", coverage_parts={"thumb": 1.0, "finger1": 1.0, "index": 1.0, "finger2": 0.0, "middle": 0.0,
                                           "ring": 0.0, "little": 0.0, "palm": 0.0},
        description="coverage of the thumb and one finger only (Fig. 8, two-finger style)"),
    "three_finger": TransferProfile(
        name="three_finger", coverage_parts={"thumb": 1.0, "finger1": 1.0, "index": 1.0, "finger2": 1.0,
                                             "middle": 1.0, "ring": 0.0, "little": 0.0, "palm": 0.0},
        description="coverage of the thumb and two fingers (Fig. 8, three-finger style)"),
}


def profile(name: str, **overrides) -> TransferProfile:
    """A named profile, optionally with fields replaced."""
    if name not in PROFILES:
        raise InvalidInputError(f"unknown transfer profile {name!r}; available: {sorted(PROFILES)}")
    return replace(PROFILES[name], **overrides) if overrides else PROFILES[name]
