"""The robot library: ``load("lwr4_sdh")`` gives a :class:`~electrograsp.kinematics.RobotModel`.

Robots live in the repository's ``robots/`` folder (one folder each; see its README), or in the
folder named by ``$ELECTROGRASP_ROBOTS``.
"""

from __future__ import annotations

import copy
import os
from functools import lru_cache
from pathlib import Path

import yaml

from .errors import ConfigError, InvalidInputError
from .kinematics.compose import compose_config, compose_urdf
from .kinematics.model import RobotModel, load_model

__all__ = ["available", "compose", "load", "robots_dir"]


def robots_dir() -> Path:
    """Folder holding the robot models."""
    env = os.environ.get("ELECTROGRASP_ROBOTS")
    path = Path(env) if env else Path(__file__).resolve().parents[1] / "robots"
    if not path.is_dir():
        raise ConfigError(f"robot folder {path} not found; set ELECTROGRASP_ROBOTS to the robots/ folder")
    return path


def available() -> tuple[str, ...]:
    """Names of the robots in :func:`robots_dir` (folders with a robot.yaml)."""
    return tuple(sorted(p.parent.name for p in robots_dir().glob("*/robot.yaml")))


# libyaml's loader when PyYAML was built with it: the human hand's robot.yaml parses ~10x faster.
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@lru_cache(maxsize=64)
def _parsed(path: Path, mtime: float) -> dict:
    try:
        return yaml.load(path.read_text(), Loader=_YAML_LOADER) or {}  # noqa: S506 - a safe loader
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path} is not valid YAML: {exc}") from exc


def _config(name: str) -> tuple[Path, dict]:
    folder = robots_dir() / name
    path = folder / "robot.yaml"
    if not path.exists():
        raise InvalidInputError(f"unknown robot {name!r}; available: {list(available())}")
    # Parsed once per file version; callers get their own copy (loading may rewrite parts of it).
    cfg = copy.deepcopy(_parsed(path, path.stat().st_mtime))
    if "compose" in cfg:
        cfg = compose_config(folder, cfg, robots_dir())
    return folder, cfg


@lru_cache(maxsize=32)
def _load_cached(name: str, where: Path, mtimes: tuple[float, ...], scale: float) -> RobotModel:
    folder, cfg = _config(name)  # ``where`` (robots_dir()) only keys the cache: $ELECTROGRASP_ROBOTS may change
    return load_model(folder, config=cfg, scale=scale)


def _mtimes(where: Path, name: str) -> tuple[float, ...]:
    """The modification times of robot ``name``'s robot.yaml in ``where`` and, for an arm + hand, of its parts'
    (the composition takes keys from them): the model cache's key, so that editing a part reloads the whole."""
    path = where / name / "robot.yaml"
    own = path.stat().st_mtime
    spec = _parsed(path, own).get("compose") or {}
    parts = [where / str(spec[k]) / "robot.yaml" for k in ("arm", "hand") if k in spec]
    return (own, *(p.stat().st_mtime for p in parts if p.exists()))


def load(name: str, *, hand_length: float | None = None) -> RobotModel:
    """Load robot ``name`` (cached until its robot.yaml, or an arm + hand's parts', changes).

    ``hand_length`` [m] scales a model that declares ``scale_reference.hand_length`` (the human hand)
    so that its hand length is the given one; lengths scale linearly, masses with the volume.
    """
    folder, cfg = _config(name)
    scale = 1.0
    if hand_length is not None:
        ref = (cfg.get("scale_reference") or {}).get("hand_length")
        if not ref:
            raise InvalidInputError(f"robot {name!r} cannot be scaled by hand length: its robot.yaml has no "
                                    "scale_reference.hand_length")
        if not hand_length > 0:
            raise InvalidInputError(f"hand_length must be > 0 [m], got {hand_length!r}")
        scale = float(hand_length) / float(ref)
    where = robots_dir()
    return _load_cached(name, where, _mtimes(where, name), scale)


def compose(name: str, *, write: bool = True) -> str:
    """Regenerate the URDF of composition ``name`` from its parts; write it unless ``write=False``."""
    folder, cfg = _config(name)
    if "compose" not in cfg:
        raise InvalidInputError(f"robot {name!r} is not a composition (its robot.yaml has no 'compose')")
    spec = cfg["compose"]
    text = compose_urdf(robots_dir() / spec["arm"], robots_dir() / spec["hand"], spec, name)
    if write:
        from ._cache import atomic_write_bytes

        atomic_write_bytes(folder / cfg.get("urdf", f"{name}.urdf"), text.encode())
    return text
