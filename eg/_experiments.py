"""The paper's experiments (section VI, Figs. 8, 10-12) as data, and the machinery the numbered examples share.

An :class:`Experiment` is a bundled session (``eg/data/sessions``), a robot, a target object, a transfer
profile and optionally an obstacle. A trial perturbs the object's pose on the table (seeded: up to
``POSE_XY_M`` and ``POSE_YAW_DEG``), plans with one method (the electrostatic transfer, or a baseline:
fingertip-position or joint-to-joint mapping, the paper's section II-B), smooths with ruckig and
verifies in PyBullet (close, lift, hold, shake). The robot's base stays where it was placed for the
nominal pose; the planner is told the perturbed pose (as a perception system would).

Private to ``eg/`` (it loads sessions through :mod:`capture`, which the core never imports).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger("eg.experiments")

DATA = Path(__file__).resolve().parent / "data"
#: Object pose perturbation of the trials: translation on the table within this radius [m], yaw within this [deg].
POSE_XY_M = 0.02
POSE_YAW_DEG = 15.0
#: Bake of each target object: grid nodes per axis (quick runs use the coarse one).
BAKE_RESOLUTION, BAKE_RESOLUTION_QUICK = 48, 32
#: The smoothed plan (1 ms samples) is handed to the simulator every this many samples.
SIM_DECIMATE = 4
#: Frames per simulated second of the rendered runs (a PNG every second): TinyRenderer costs ~30 ms a frame. Quick
#: runs (CI's) render a coarse film: the same code path at a quarter of the frames.
RENDER_FPS, RENDER_FPS_QUICK = 12, 3
#: Methods compared.
METHODS = ("electrostatic", "fingertip", "joint")
#: The baselines run on the first this many of an experiment's poses (the same poses the transfer gets): the whole
#: report must finish in 10 minutes on 2 cores (with 5, and the grasps now holding through the whole lift, hold
#: and shake, it took 11 min 13 s).
BASELINE_SEEDS = 3
#: Confidence of the success rates' intervals (Wilson score): 95 %, z = 1.96 standard normal quantile.
CONFIDENCE_Z = 1.959963984540054
#: Thread counts set to 1 in the trial workers' environment.
WORKER_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@dataclass(frozen=True)
class Experiment:
    """One experiment of the report."""

    name: str  # row label
    session: str  # bundled session (eg/data/sessions/<session>)
    robot: str  # robot name (robots/)
    target: str | None = None  # target object (library name); None: the session's own (reconstructed) object
    profile: str = "paper"  # transfer profile (electrograsp.transfer.PROFILES)
    obstacle: bool = False  # put a box across the demonstrated approach
    figure: str = ""  # the paper's figure it reproduces
    methods: tuple[str, ...] = METHODS  # methods run


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment("spray bottle, SDH", "spray_bottle", "lwr4_sdh", figure="Fig. 10"),
    Experiment("spray bottle, Shadow", "spray_bottle", "lwr4_shadow", figure="Fig. 10"),
    Experiment("spray bottle, Metamorphic", "spray_bottle", "lwr4_metamorphic", figure="Fig. 10"),
    Experiment("bottle to can, SDH", "spray_bottle", "lwr4_sdh", target="soda_can", figure="Fig. 11"),
    Experiment("sphere two-finger, SDH", "sphere_two_finger", "lwr4_sdh", target="sphere", profile="two_finger",
               figure="Fig. 8"),
    Experiment("sphere three-finger, SDH", "sphere_three_finger", "lwr4_sdh", target="sphere",
               profile="three_finger", figure="Fig. 8"),
    Experiment("obstacle, force closure, SDH", "spray_bottle", "lwr4_sdh", profile="stable", obstacle=True,
               figure="Fig. 12"),
    Experiment("obstacle, precision, SDH", "spray_bottle", "lwr4_sdh", profile="precision", obstacle=True,
               figure="Fig. 12", methods=("electrostatic", "fingertip")),
)


@dataclass
class Context:
    """What the trials of a run share (loaded once per process)."""

    out: Path
    quick: bool = False
    cache: Path | None = None
    sessions: dict = field(default_factory=dict)
    fields: dict = field(default_factory=dict)
    encodings: dict = field(default_factory=dict)
    bases: dict = field(default_factory=dict)  # experiment name -> object_from_base at the nominal pose

    def session(self, name: str):
        from capture.session import load_session

        if name not in self.sessions:
            self.sessions[name] = load_session(DATA / "sessions" / name)
        return self.sessions[name]

    def field(self, key: str, mesh):
        from electrograsp.electrostatics import BakeParams, charge

        if key not in self.fields:
            res = BAKE_RESOLUTION_QUICK if self.quick else BAKE_RESOLUTION
            cache = self.cache if self.cache is not None else True
            self.fields[key] = charge(mesh, cache=cache).bake(params=BakeParams(resolution=res), cache=cache)
        return self.fields[key]


def session_field_key(exp: Experiment) -> str:
    """The key of the field of the object ``exp``'s session was demonstrated on (Context.fields)."""
    return f"session:{exp.session}"


def target_field_key(exp: Experiment) -> str:
    """The key of the field of the object the robot grasps: the session's own, or a library object's name."""
    return session_field_key(exp) if exp.target is None else exp.target


def target_mesh(ctx: Context, exp: Experiment):
    """The object the robot grasps (object frame) and its field's key (:func:`target_field_key`)."""
    from electrograsp.objects import named

    mesh = ctx.session(exp.session).object_mesh.copy() if exp.target is None else named(exp.target)
    return mesh, target_field_key(exp)


def perturbation(seed: int) -> np.ndarray:
    """A seeded table-plane rigid motion (4, 4): translation within POSE_XY_M, yaw within POSE_YAW_DEG."""
    rng = np.random.default_rng([seed, 7])
    r = POSE_XY_M * np.sqrt(rng.uniform())
    a = rng.uniform(0, 2 * np.pi)
    yaw = np.radians(rng.uniform(-POSE_YAW_DEG, POSE_YAW_DEG))
    t = np.eye(4)
    t[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    t[:2, 3] = [r * np.cos(a), r * np.sin(a)]
    return t


#: Where the obstacle stands on the line from the object's axis to the demonstrated start (fraction of it).
OBSTACLE_AT = 0.65


def obstacle_box(human_centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A box (extents [m], pose in the object frame) standing on the table across the demonstrated
    approach, OBSTACLE_AT of the way from the object to where the hand started."""
    start = human_centre[0]
    mid = OBSTACLE_AT * start
    d = start[:2] / max(np.linalg.norm(start[:2]), 1e-9)
    ext = np.array([0.03, 0.22, 0.16])
    pose = np.eye(4)
    yaw = np.arctan2(d[1], d[0])
    pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    pose[:3, 3] = [mid[0], mid[1], ext[2] / 2]
    return ext, pose


def run_trial(ctx: Context, exp: Experiment, method: str, seed: int, *, render: bool = False) -> dict:
    """Plan with ``method`` for one perturbed pose and verify; returns the trial's record."""
    import trimesh

    from electrograsp import robots
    from electrograsp.sim._scene import Obstacle
    from electrograsp.sim.verify import VerifyParams, verify_grasp
    from electrograsp.transfer import (
        demonstrated_closing,
        encode,
        encode_demonstration,
        fingertip_mapping,
        joint_mapping,
        palm_pair,
        place_base,
        plan_transfer,
        point_pairs,
        profile,
        standing_frame,
    )
    from electrograsp.transfer.plan import SMOOTH_CYCLE, _angle, executed_trajectory
    from electrograsp.transfer.scene import planning_scene

    t0 = time.perf_counter()
    session = ctx.session(exp.session)
    demo = session.demonstration()
    prof = profile(exp.profile, **({"T": 30, "max_iterations": 15} if ctx.quick else {"T": 40, "max_iterations": 25}))
    steps = prof.T + 1
    key = (exp.session, steps)
    if key not in ctx.encodings:  # the demonstration in its own object's field
        ctx.encodings[key] = encode_demonstration(demo, ctx.field(session_field_key(exp), session.object_mesh),
                                                  steps)
    human, qh = ctx.encodings[key]
    mesh, mesh_key = target_mesh(ctx, exp)
    fld = ctx.field(mesh_key, mesh)
    model = robots.load(exp.robot)
    # The target stands where the demonstrated object stood (the same table spot, bottoms level); the
    # demonstration's positions move into its frame, its electric coordinates stay as they are.
    target_from_session = standing_frame(session.object_mesh.bounds, mesh.bounds)
    human = human.moved(target_from_session)
    world_from_object = demo.world_from_object @ np.linalg.inv(target_from_session)
    table = (np.linalg.inv(world_from_object) @ np.array([0.0, 0.0, 0.0, 1.0]))[2]
    obstacles_obj = []
    obstacles_world = []
    if exp.obstacle:
        ext, pose = obstacle_box(human.grasp_centre)
        obstacles_obj.append(trimesh.primitives.Box(extents=ext, transform=pose))  # an exact box to the planner
        obstacles_world.append(Obstacle.box(ext, world_from_object @ pose))
    hand = demo.model()  # the demonstrated hand
    pairs = point_pairs(hand, model, prof.kinds)
    # The base is placed for the nominal object pose around the table, once per experiment (every seed and method
    # shares it; the robot stays while the object moves). The obstacles do not move it: as on a real bench, where
    # the arm is bolted down and the obstacle is put between it and the object, the robot stands where it stands
    # without them (the plan must find the way around; a base moved aside made the approach the easy part).
    if exp.name not in ctx.bases:
        ctx.bases[exp.name] = place_base(model, human, table, pairs, scene_at=lambda b: planning_scene(
            [], np.linalg.inv(b), table, world_from_object))
    base_nominal = ctx.bases[exp.name]
    base_world = world_from_object @ base_nominal
    # The object moved on the table (about its own vertical axis): the robot stays.
    delta = perturbation(seed)
    world_obj = world_from_object.copy()
    world_obj[:3, :3] = delta[:3, :3] @ world_obj[:3, :3]
    world_obj[:2, 3] += delta[:2, 3]
    object_from_base = np.linalg.inv(world_obj) @ base_world
    # The obstacles stay where they stood: in the moved object's frame (as the planner takes them) they move back.
    moved_from_nominal = np.linalg.inv(world_obj) @ world_from_object
    obstacles_obj = [o.copy().apply_transform(moved_from_nominal) for o in obstacles_obj]
    info: dict = {}
    if method == "electrostatic":
        plan = plan_transfer(demo, model, fld, prof, object_mesh=mesh, obstacles=obstacles_obj,
                             object_from_base=object_from_base, human=human, world_from_object=world_obj)
        q, sq = plan.q, plan.smooth_q
        info = plan.aico
        closing = plan.close_direction
    else:
        if method == "fingertip":
            q = fingertip_mapping(human, pairs, model, object_from_base)
        elif method == "joint":
            q = joint_mapping(human, qh, hand, model, object_from_base)
        else:
            raise ValueError(f"unknown method {method!r}")
        closing = demonstrated_closing(demo, model, q[-1], mesh, object_from_base, human)  # the plan's rule
        sq = np.asarray(executed_trajectory(model, q, mesh, object_from_base, table, obstacles_obj,
                                            world_from_object=world_obj, close_direction=closing)[0].q)
    plan_s = time.perf_counter() - t0
    # The fingertips' final (u, v) error, and where the palm faces (every method alike; the transfer targets it).
    palm = palm_pair(hand, model)
    measured = list(pairs) + ([palm] if palm is not None else [])
    final = encode(fld, model, q[-1:], human.t[-1:], object_from_base=object_from_base,
                   points=[p.robot for p in measured])
    errs = _angle(final.uvp[0], human.select([p.human for p in measured]).uvp[-1])
    err = errs[:len(pairs)]
    palm_err = None if palm is None else float(errs[-1])
    # A trial that collided in the approach, or dropped the object in the lift, has failed: unless rendered, its
    # run ends there.
    fps = RENDER_FPS_QUICK if ctx.quick else RENDER_FPS
    vparams = (VerifyParams(render=render, video=render, fps=fps, png_stride=fps) if render
               else VerifyParams(stop_on_collision=True, stop_when_dropped=True))
    out_dir = ctx.out / "runs" / _slug(f"{exp.name} {method} {seed}") if render else None
    t1 = time.perf_counter()
    res = verify_grasp(model, sq[::SIM_DECIMATE], SMOOTH_CYCLE * SIM_DECIMATE, mesh, world_obj, base_world,
                       obstacles=obstacles_world, params=vparams, out_dir=out_dir,
                       close_direction=closing,
                       cache_dir=(ctx.cache / "vhacd") if ctx.cache else None)
    record = {"experiment": exp.name, "method": method, "seed": seed, "success": bool(res.success),
              "reason": res.reason, "final_uv_error_median_rad": float(np.median(err)),
              "final_uv_error_rad": err.tolist(), "final_palm_uv_error_rad": palm_err, "planning_s": plan_s,
              "verify_s": time.perf_counter() - t1, "planner": info, "verify": res.to_dict()}
    return record


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.lower()).strip("_")


def wilson_interval(successes: int, trials: int, z: float = CONFIDENCE_Z) -> tuple[float, float]:
    """The Wilson score interval (lower, upper) of a success rate from ``successes`` of ``trials`` Bernoulli
    trials, at the normal quantile ``z`` (1.96: 95 %). Unlike the normal approximation p +- z sqrt(p (1 - p) / n)
    it stays within [0, 1] and does not collapse to a point at 0 or n successes: with 10 trials, 8 successes give
    (0.49, 0.94), so a difference of two trials between two methods is within the noise."""
    if not (isinstance(trials, int | np.integer) and isinstance(successes, int | np.integer)) or trials < 1 \
            or not 0 <= successes <= trials or not z > 0:
        raise ValueError(f"wilson_interval needs 0 <= successes <= trials, trials >= 1 and z > 0, got "
                         f"{successes!r} of {trials!r} at z = {z!r}")
    p, z2 = successes / trials, z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z / (1 + z2 / trials) * np.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials))
    # at 0 or n successes one end is exactly 0 or 1 (round-off would leave it a hair inside)
    lower = 0.0 if successes == 0 else float(max(0.0, centre - half))
    upper = 1.0 if successes == trials else float(min(1.0, centre + half))
    return lower, upper


def aggregate(records: list[dict]) -> list[dict]:
    """One row per (experiment, method): success rate (and its 95 % Wilson interval), median uv error,
    planning time, collisions."""
    rows = []
    keys = []
    for r in records:
        k = (r["experiment"], r["method"])
        if k not in keys:
            keys.append(k)
    for exp, method in keys:
        rs = [r for r in records if r["experiment"] == exp and r["method"] == method]
        collided = [bool((r["verify"].get("collision") or {}).get("collided", False)) for r in rs]
        wins = sum(bool(r["success"]) for r in rs)
        rows.append({"experiment": exp, "method": method, "trials": len(rs), "success_rate": wins / len(rs),
                     "success_ci95": wilson_interval(wins, len(rs)),
                     "final_uv_error_median_rad": float(np.median([r["final_uv_error_median_rad"] for r in rs])),
                     "final_palm_uv_error_median_rad": _median([r.get("final_palm_uv_error_rad") for r in rs]),
                     "planning_s_median": float(np.median([r["planning_s"] for r in rs])),
                     "collisions": int(np.sum(collided)),
                     "epsilon_median": _median([r["verify"].get("epsilon") for r in rs])})
    return rows


def _median(values) -> float | None:
    v = [x for x in values if x is not None and np.isfinite(x)]
    return float(np.median(v)) if v else None


def write_report(out: Path, records: list[dict], meta: dict) -> tuple[Path, Path]:
    """``report.json`` (every trial and the table) and ``report.md`` (the table, figures, videos), atomically."""
    from electrograsp._cache import atomic_write_bytes

    rows = aggregate(records)
    data = {"meta": meta, "table": rows, "trials": records}
    jpath = out / "report.json"
    atomic_write_bytes(jpath, json.dumps(data, indent=1, default=_json_default).encode())
    lines = ["# electrograsp: transfer experiments", "",
             f"Generated by `{meta.get('command', 'electrograsp demo')}` on {meta.get('date', '')}; "
             f"{meta.get('seeds')} seeds per experiment for the transfer, the first "
             f"{meta.get('baseline_seeds', meta.get('seeds'))} of them for the baselines (object pose perturbed by up "
             f"to {POSE_XY_M * 100:.0f} cm and "
             f"{POSE_YAW_DEG:.0f} deg); every number below comes from `report.json` of this run.", "",
             "| experiment | method | trials | success (95 % interval) | final (u, v) error median [rad] "
             "| palm (u, v) error median [rad] | planning [s] | collisions | epsilon median |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        eps = "-" if r["epsilon_median"] is None else f"{r['epsilon_median']:.3f}"
        palm = "-" if r["final_palm_uv_error_median_rad"] is None else f"{r['final_palm_uv_error_median_rad']:.3f}"
        lo, hi = r["success_ci95"]
        lines.append(f"| {r['experiment']} | {r['method']} | {r['trials']} | {100 * r['success_rate']:.0f} % "
                     f"({100 * lo:.0f}-{100 * hi:.0f}) | "
                     f"{r['final_uv_error_median_rad']:.3f} | {palm} | {r['planning_s_median']:.1f} "
                     f"| {r['collisions']} | {eps} |")
    failed = [r for r in records if r["method"] == "electrostatic" and not r["success"]]
    if failed:
        lines += ["", "## Failed trials of the electrostatic transfer", "",
                  "The verifier's failed criteria, then what the closing did that explains them (its diagnosis).", ""]
        for r in failed:
            why = (r.get("verify") or {}).get("diagnosis") or ""
            lines.append(f"- {r['experiment']}, pose {r['seed']}: {r['reason']}" + (f". *{why}*" if why else ""))
    warned = [r for r in records if r.get("warnings")]
    if warned:
        lines += ["", "## Warnings", "", "What the planner and the verifier warned of, per trial.", ""]
        for r in warned:
            lines += [f"- {r['experiment']}, {r['method']}, pose {r['seed']}: {w}" for w in r["warnings"]]
    media = meta.get("media", {})
    if media:
        lines += ["", "## Runs rendered (seed 0, electrostatic transfer)", ""]
        for name, files in media.items():
            links = ", ".join(f"[{Path(f).name}]({Path(f).relative_to(out)})" for f in files)
            lines.append(f"- {name}: {links}")
    lines += ["", "Success intervals: 95 % Wilson score intervals of the rate over the trials (ten trials leave "
              "about +-25 points: rates that differ by one or two trials are not told apart).", "",
              "Methods: `electrostatic` (this toolkit: AICO on electric coordinates and coverage), `fingertip` "
              "(fingertip positions mapped, section II-B), `joint` (joint-to-joint mapping, section II-B).", ""]
    mpath = out / "report.md"
    atomic_write_bytes(mpath, "\n".join(lines).encode())
    return mpath, jpath


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    return str(o)


__all__ = ["BASELINE_SEEDS", "EXPERIMENTS", "METHODS", "Context", "Experiment", "aggregate", "obstacle_box",
           "perturbation", "run_all", "run_trial", "target_mesh", "wilson_interval", "write_report"]


class _TrialLog(logging.Handler):
    """Collects a trial's warnings (and errors) as "logger: message" lines for its record: from a pool worker
    they would otherwise go to the shared stderr, into the middle of the parent's progress line."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(f"{record.name}: {record.getMessage()}")


def _worker_context(out: Path, quick: bool, cache: Path | None) -> Context:
    """The pool worker's Context, made on its first job (for another output folder, anew): its sessions and fields
    load once per process."""
    global _CTX
    if "_CTX" not in globals() or _CTX.out != out:
        _CTX = Context(out=out, quick=quick, cache=cache)
    return _CTX


def _worker(args):
    """One trial in a pool worker (each process keeps its own Context: sessions and fields load once); the
    trial's warnings are in its record (``warnings``), not on stderr."""
    out, quick, cache, exp, method, seed, render = args
    root = logging.getLogger()
    collect = _TrialLog()
    # A spawned worker's root logger has no handler of its own, and Python's last resort would print to stderr:
    # with this one on the chain, the last resort is not used.
    root.addHandler(collect)
    try:
        ctx = _worker_context(out, quick, cache)
        try:
            rec = run_trial(ctx, exp, method, seed, render=render)
        except Exception as exc:  # noqa: BLE001 - a failed trial is a row of the report, not a crash of the run
            log.exception("trial %s / %s / %d failed", exp.name, method, seed)
            rec = {"experiment": exp.name, "method": method, "seed": seed, "success": False,
                   "reason": f"error: {type(exc).__name__}: {exc}", "final_uv_error_median_rad": float("nan"),
                   "final_uv_error_rad": [], "final_palm_uv_error_rad": None, "planning_s": float("nan"),
                   "verify_s": float("nan"), "planner": {}, "verify": {}}
    finally:
        root.removeHandler(collect)
    rec["warnings"] = collect.messages
    return rec


def _field_owners(experiments) -> list[tuple[Experiment, bool]]:
    """(experiment, its target's field (True) or its session's (False)) for each distinct field the experiments
    use, first use first."""
    seen, owners = set(), []
    for exp in experiments:
        for target, key in ((False, session_field_key(exp)), (True, target_field_key(exp))):
            if key not in seen:
                seen.add(key)
                owners.append((exp, target))
    return owners


def _bake_worker(args) -> None:
    """Charge and bake one field in a pool worker, into the disk cache (and the worker's Context). Run once per
    distinct field before the trials: else the first trial of each worker, started together, would both solve
    and bake the same object. In the workers, on one thread each, so that the fields are the bits the trials
    would have computed themselves (a charge solve on two BLAS threads differs in the last bits, and the planning
    and simulation downstream are sensitive to them: a report from fields baked in the parent differed by one
    or two trials of ten in four experiments)."""
    out, quick, cache, exp, target = args
    ctx = _worker_context(out, quick, cache)
    if target:
        mesh, key = target_mesh(ctx, exp)
        ctx.field(key, mesh)
    else:
        ctx.field(session_field_key(exp), ctx.session(exp.session).object_mesh)


def run_all(out: Path, *, experiments=EXPERIMENTS, seeds: int = 10, quick: bool = False, workers: int = 2,
            cache: Path | None = None, progress=None, baseline_seeds: int | None = None) -> list[dict]:
    """Every (experiment, method, seed) trial, in ``workers`` processes: the transfer over ``seeds`` poses, the
    baselines over the first ``baseline_seeds`` of them (default: BASELINE_SEEDS, at most ``seeds``); seed 0 of
    the electrostatic transfer of each experiment is rendered (frames and an MP4 under ``out/runs``)."""
    import multiprocessing as mp

    nb = min(seeds, BASELINE_SEEDS if baseline_seeds is None else baseline_seeds)
    jobs = [(out, quick, cache, exp, method, seed, method == "electrostatic" and seed == 0)
            for exp in experiments for method in exp.methods
            for seed in range(seeds if method == "electrostatic" else nb)]
    records = []
    if workers <= 1:
        for k, job in enumerate(jobs):
            records.append(_worker(job))
            if progress:
                progress(k + 1, len(jobs))
        return records
    # The transfer's trials (2-3 times a baseline's) first, so that the short ones fill the last workers' gaps;
    # the records come back in the jobs' order.
    order = sorted(range(len(jobs)), key=lambda i: jobs[i][4] != "electrostatic")
    with _one_thread_per_worker(), mp.get_context("spawn").Pool(workers) as pool:
        pool.map(_bake_worker, [(out, quick, cache, exp, target) for exp, target in _field_owners(experiments)],
                 chunksize=1)
        for k, rec in enumerate(pool.imap(_worker, [jobs[i] for i in order])):
            records.append(rec)
            if progress:
                progress(k + 1, len(jobs))
    back = np.argsort(order)
    return [records[i] for i in back]


@contextlib.contextmanager
def _one_thread_per_worker():
    """Spawned workers start with one BLAS/OpenMP/numba thread each (set in the environment they inherit, before
    they import numpy): ``workers`` processes already fill the cores, and each one's threads on top of them
    only contend (the parent's own settings are restored on exit)."""
    saved = {k: os.environ.get(k) for k in WORKER_THREAD_VARS}
    os.environ.update({k: "1" for k in WORKER_THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def example_main(argv, experiments, doc: str, *, name: str, quick_experiments: int = 2) -> int:
    """The command line every experiment example shares: run, write ``report.md``/``report.json`` in ``-o``;
    ``--quick`` runs the first ``quick_experiments`` of ``experiments``."""
    import argparse
    import datetime
    import sys

    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--out", type=Path, default=Path("out") / name,
                        help=f"output folder (default out/{name})")
    parser.add_argument("--quick", action="store_true", help="one seed, coarse grids, the first experiment or two")
    parser.add_argument("--seeds", type=int, default=None, help="object poses per experiment (default 10; quick 1)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: 2, quick: 1)")
    parser.add_argument("--baseline-seeds", type=int, default=None,
                        help=f"poses per experiment for the baselines (default {BASELINE_SEEDS}, at most --seeds)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    seeds = args.seeds or (1 if args.quick else 10)
    workers = args.workers or (1 if args.quick else min(2, os.cpu_count() or 1))
    exps = [e for e in experiments][: quick_experiments if args.quick else None]
    if args.quick:
        exps = [Experiment(e.name, e.session, e.robot, e.target, e.profile, e.obstacle, e.figure,
                           e.methods[:2]) for e in exps]
    args.out.mkdir(parents=True, exist_ok=True)
    cache = Path(os.environ.get("ELECTROGRASP_CACHE", Path(".cache") / "electrograsp"))
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        print(f"\r{name}: trial {done}/{total}", end="", file=sys.stderr, flush=True)

    records = run_all(args.out, experiments=exps, seeds=seeds, quick=args.quick, workers=workers, cache=cache,
                      progress=progress, baseline_seeds=args.baseline_seeds)
    print(file=sys.stderr)
    media = {}
    for r in records:
        if r["method"] == "electrostatic" and r["seed"] == 0 and r.get("verify", {}).get("video"):
            media[r["experiment"]] = [r["verify"]["video"]] + list(r["verify"].get("frames", []))[-1:]
    meta = {"command": " ".join(["python", f"eg/{name}.py", *(argv or sys.argv[1:])]),
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"), "seeds": seeds,
            "baseline_seeds": min(seeds, BASELINE_SEEDS if args.baseline_seeds is None else args.baseline_seeds),
            "quick": args.quick, "workers": workers, "seconds": time.perf_counter() - t0, "media": media}
    md, js = write_report(args.out, records, meta)
    for row in aggregate(records):
        print(f"{row['experiment']:32s} {row['method']:13s} success {100 * row['success_rate']:5.1f} %  "
              f"(u, v) error {row['final_uv_error_median_rad']:.3f} rad")
    print(f"report: {md} ({js}), {meta['seconds']:.0f} s")
    return 0
