"""Robot models: a URDF plus its ``robot.yaml`` (see ``robots/README.md``), ready for batched kinematics.

Planning variables are the *actuated* joints ``q (n,)``; every moving joint follows from them through
the coupling map ``q_joints = C @ q + offset`` (``C (n_joints, n)``): an actuated joint has a unit row,
a coupled one its multiplier in its master's column.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..errors import ConfigError, InvalidInputError
from .urdf import Geometry, Urdf, parse_urdf

__all__ = ["InteractionPoint", "ProxySurface", "RobotModel", "load_model"]

log = logging.getLogger(__name__)

ROLES_FINGERS = ("thumb", "index", "middle", "ring", "little", "finger1", "finger2", "finger3")


@dataclass(frozen=True)
class InteractionPoint:
    """A point the method tracks: ``link`` name, ``offset (3,)`` [m] in the link frame, semantic ``role``."""

    name: str
    link: str
    offset: np.ndarray = field(repr=False)
    role: str


@dataclass(frozen=True)
class ProxySurface:
    """The flux proxy: triangles fixed to links, CCW about normals pointing into the hand.

    ``link_of (W,)`` link names; ``triangles (W, 3, 3)`` [m] in each link's frame; ``part (W,)`` the
    hand part (palm, thumb, index, ...) each triangle belongs to.
    """

    link_of: tuple[str, ...]
    triangles: np.ndarray = field(repr=False)
    part: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.link_of)


@dataclass(eq=False)
class RobotModel:
    """Kinematic model of one robot (arm, hand, or arm + hand).

    ``joint_names`` moving joints in topological order; ``actuated`` names of the planning variables;
    ``coupling (n_joints, n)`` and ``coupling_offset (n_joints,)``; ``lower``, ``upper``, ``velocity``,
    ``effort`` (n,) limits of the actuated joints [rad, rad/s, N m]; ``acceleration``, ``jerk`` (n,)
    smoothing limits; ``home (n,)``; ``points`` interaction points; ``proxy`` flux proxy surface.
    """

    name: str
    urdf: Urdf
    folder: Path
    config: dict
    link_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    actuated: tuple[str, ...]
    coupling: np.ndarray
    coupling_offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    home: np.ndarray
    points: tuple[InteractionPoint, ...]
    proxy: ProxySurface
    finger_map: dict[str, tuple[str, ...]]
    scale: float = 1.0  # body lengths relative to the URDF file (hand length scaling)
    grip_torque_scale: float | None = None  # robot.yaml's grip_torque_scale: the closing torque of the hand's grip
    #   as a fraction of each closing joint's URDF effort (None: the verification's default)
    contact_timestep: float | None = None  # robot.yaml's contact_timestep [s]: the verification's step once the hand
    #   holds the object, for a hand whose light links need a finer one (None: the verification's step)

    @property
    def dof(self) -> int:
        """Number of planning variables (actuated joints)."""
        return len(self.actuated)

    @property
    def urdf_path(self) -> Path:
        return self.folder / self.config["urdf"]

    def link_index(self, name: str) -> int:
        try:
            return self.link_names.index(name)
        except ValueError:
            raise InvalidInputError(f"{self.name} has no link {name!r}; links: {list(self.link_names)}") from None

    def point_index(self, role_or_name: str) -> int:
        for i, p in enumerate(self.points):
            if role_or_name in (p.name, p.role):
                return i
        raise InvalidInputError(f"{self.name} has no interaction point {role_or_name!r}; "
                                f"valid: {[p.name for p in self.points]}")

    def collisions(self) -> dict[str, tuple[Geometry, ...]]:
        """Collision primitives per link (link frame)."""
        return {n: self.urdf.links[n].collisions for n in self.link_names if self.urdf.links[n].collisions}

    def joint_values(self, q) -> np.ndarray:
        """All moving joints' values (..., n_joints) from actuated ``q (..., n)``."""
        q = np.asarray(q, dtype=float)
        return q @ self.coupling.T + self.coupling_offset

    def joint_signs(self, values, what: str) -> np.ndarray:
        """``values`` as (n,) floats in {-1, 0, +1}, one per actuated joint (a closing direction); else
        :class:`InvalidInputError` naming ``what``."""
        try:
            signs = np.array(values, dtype=float)
        except (TypeError, ValueError):
            signs = None
        if signs is None or signs.shape != (self.dof,) or not np.isin(signs, (-1.0, 0.0, 1.0)).all():
            raise InvalidInputError(f"{what} must be {self.dof} values in {{-1, 0, +1}} (one per actuated joint of "
                                    f"{self.name}), got {values!r}")
        return signs

    def check_limits(self, q, *, tol: float = 1e-9) -> None:
        """Raise :class:`InvalidInputError` naming the first actuated joint outside its limits."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[-1] != self.dof:
            raise InvalidInputError(f"{self.name} has {self.dof} actuated joints, got q with shape {q.shape}")
        low = q < self.lower - tol
        high = q > self.upper + tol
        if low.any() or high.any():
            t, j = np.argwhere(low | high)[0]
            raise InvalidInputError(f"{self.name} joint {self.actuated[j]} = {q[t, j]:.4f} rad at row {t} is "
                                    f"outside [{self.lower[j]:.4f}, {self.upper[j]:.4f}]")


def _vec3(value, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ConfigError(f"{what} must be three finite numbers, got {value!r}")
    return arr


def load_model(folder: str | Path, *, config: dict | None = None, scale: float = 1.0) -> RobotModel:
    """Load ``folder/robot.yaml`` and its URDF into a :class:`RobotModel`.

    ``scale`` multiplies every body length (links, points, proxy surface, grasp centre): a scaled
    model is for kinematics (its ``urdf_path`` still names the unscaled file).
    """
    folder = Path(folder)
    if config is None:
        cfg_path = folder / "robot.yaml"
        if not cfg_path.exists():
            raise ConfigError(f"{folder} has no robot.yaml")
        try:
            config = yaml.safe_load(cfg_path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(f"{cfg_path} is not valid YAML: {exc}") from exc
    name = config.get("name", folder.name)
    if "urdf" not in config:
        raise ConfigError(f"{name}: robot.yaml needs a 'urdf' key")
    urdf = parse_urdf(folder / config["urdf"])
    if scale != 1.0:
        urdf = urdf.scaled(scale)
        config = dict(config)
        if "grasp_center" in config:
            gc = dict(config["grasp_center"])
            gc["offset"] = [float(v) * scale for v in gc.get("offset", (0, 0, 0))]
            config["grasp_center"] = gc
    base = config.get("base_link", urdf.root)
    if base != urdf.root:
        raise ConfigError(f"{name}: base_link {base!r} is not the URDF root {urdf.root!r}")

    # Topological order of links and moving joints.
    children: dict[str, list] = {}
    for j in urdf.joints.values():
        children.setdefault(j.parent, []).append(j)
    link_names: list[str] = []
    joint_order: list = []
    stack = [urdf.root]
    while stack:
        ln = stack.pop(0)
        link_names.append(ln)
        for j in sorted(children.get(ln, []), key=lambda j: j.name):
            joint_order.append(j)
            stack.append(j.child)
    moving = [j for j in joint_order if j.kind != "fixed"]
    joint_names = tuple(j.name for j in moving)

    coupled = {}
    for c in config.get("couplings", []) or []:
        try:
            coupled[c["joint"]] = (c["master"], float(c.get("multiplier", 1.0)), float(c.get("offset", 0.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{name}: bad coupling entry {c!r}: needs joint, master, multiplier") from exc
    act_cfg = config.get("actuated")
    if act_cfg is None:
        act_cfg = [{"name": n} for n in joint_names if n not in coupled]
    actuated = tuple(a["name"] for a in act_cfg)
    for a in actuated:
        if a not in joint_names:
            raise ConfigError(f"{name}: actuated joint {a!r} is not a moving joint of the URDF; valid: {joint_names}")
        if a in coupled:
            raise ConfigError(f"{name}: joint {a!r} is both actuated and coupled")
    missing = [n for n in joint_names if n not in actuated and n not in coupled]
    if missing:
        raise ConfigError(f"{name}: moving joints {missing} are neither actuated nor coupled in robot.yaml")
    n = len(actuated)
    cm = np.zeros((len(joint_names), n))
    off = np.zeros(len(joint_names))
    for i, jn in enumerate(joint_names):
        if jn in coupled:
            master, mult, o = coupled[jn]
            if master not in actuated:
                raise ConfigError(f"{name}: coupling master {master!r} of {jn!r} must be an actuated joint")
            cm[i, actuated.index(master)] = mult
            off[i] = o
        else:
            cm[i, actuated.index(jn)] = 1.0
    joints = [urdf.joints[a] for a in actuated]
    lower = np.array([j.lower for j in joints])
    upper = np.array([j.upper for j in joints])
    velocity = np.array([j.velocity for j in joints])
    effort = np.array([j.effort for j in joints])
    acc = np.array([float(a.get("acceleration", np.inf)) for a in act_cfg])
    jerk = np.array([float(a.get("jerk", np.inf)) for a in act_cfg])
    home_cfg = config.get("home", {}) or {}
    unknown = set(home_cfg) - set(actuated)
    if unknown:
        raise ConfigError(f"{name}: home names unknown actuated joints {sorted(unknown)}")
    home = np.array([float(home_cfg.get(a, 0.0)) for a in actuated])

    points = []
    for p in config.get("interaction_points", []) or []:
        try:
            pt = InteractionPoint(p["name"], p["link"],
                                  scale * _vec3(p.get("offset", (0, 0, 0)), f"point {p['name']} offset"),
                                  p.get("role", p["name"]))
        except KeyError as exc:
            raise ConfigError(f"{name}: interaction point {p!r} needs name and link") from exc
        if pt.link not in urdf.links:
            raise ConfigError(f"{name}: interaction point {pt.name} is on unknown link {pt.link!r}")
        points.append(pt)
    link_of, tris, parts = [], [], []
    for s in config.get("proxy_surface", []) or []:
        if s.get("link") not in urdf.links:
            raise ConfigError(f"{name}: proxy surface on unknown link {s.get('link')!r}")
        for t in s.get("triangles", []):
            arr = np.asarray(t, dtype=float)
            if arr.shape != (3, 3) or not np.isfinite(arr).all():
                raise ConfigError(f"{name}: proxy triangle on {s['link']} must be 3 vertices of 3 numbers")
            link_of.append(s["link"])
            tris.append(arr * scale)
            parts.append(str(s.get("part", "palm")))
    proxy = ProxySurface(tuple(link_of), np.array(tris).reshape(-1, 3, 3), tuple(parts))
    finger_map = {k: tuple(v) for k, v in (config.get("finger_map", {}) or {}).items()}
    model = RobotModel(name, urdf, folder, config, tuple(link_names), joint_names, actuated, cm, off, lower, upper,
                       velocity, effort, acc, jerk, home, tuple(points), proxy, finger_map)
    model.scale = scale
    model.grip_torque_scale = _grip_torque_scale(name, config.get("grip_torque_scale"))
    model.contact_timestep = _contact_timestep(name, config.get("contact_timestep"))
    return model


#: The finest contact step a robot.yaml may ask for [s] (1/2000 s: a 4x finer step than any bundled hand needs).
MIN_CONTACT_TIMESTEP = 5e-4
#: The coarsest [s] (1/100 s: beyond it PyBullet's contacts, at 1/240 s by default, only get worse).
MAX_CONTACT_TIMESTEP = 0.01


def _contact_timestep(name: str, value) -> float | None:
    if value is None:
        return None
    if (isinstance(value, bool) or not isinstance(value, int | float)
            or not MIN_CONTACT_TIMESTEP <= value <= MAX_CONTACT_TIMESTEP):
        raise ConfigError(f"{name}: contact_timestep must be a step in [{MIN_CONTACT_TIMESTEP}, "
                          f"{MAX_CONTACT_TIMESTEP}] s, got {value!r}")
    return float(value)


def _grip_torque_scale(name: str, value) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value <= 1:
        raise ConfigError(f"{name}: grip_torque_scale must be a number in (0, 1] (a fraction of the URDF "
                          f"efforts), got {value!r}")
    return float(value)
