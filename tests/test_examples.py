"""Every numbered example in ``eg/`` runs headless with ``--quick`` and writes what it promises."""

from __future__ import annotations

import importlib.util
import json
import math
import statistics
import sys
from pathlib import Path

import pytest

EG = Path(__file__).resolve().parents[1] / "eg"
EXAMPLES = sorted(EG.glob("[0-9]*.py"))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Files each example writes into its output folder.
EXPECTED = {"01_charge_and_field.py": ("charge_and_field.png", "coordinates.png", "field.json"),
            **{f"{n}.py": ("report.md", "report.json") for n in ("02_three_hands", "03_bottle_to_can",
                                                                 "04_sphere_styles", "05_obstacle", "06_report")}}


def _load(path: Path):
    name = "eg_" + path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


#: The examples run two at a time (each plans its trials in one process): the longest first, and the first two on
#: different objects so that they do not bake the same field side by side.
RUN_ORDER = ("02_three_hands", "04_sphere_styles", "06_report", "05_obstacle", "03_bottle_to_can",
             "01_charge_and_field")
#: Lines of an example's output kept in a failure's message.
LOG_TAIL = 40


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Run each example once with ``--quick`` as a user would (``python eg/NN_name.py --quick -o OUT``), two at a
    time: name -> (module, output folder, exit status, its output). The examples start from one empty cache, as
    ``make demo`` does: the first to need an object's field charges and bakes it, the others read it."""
    import os
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    cache = tmp_path_factory.mktemp("cache")
    # One thread each: two examples already fill the two cores, and threads on top of them only contend.
    env = {**os.environ, "ELECTROGRASP_CACHE": str(cache), **{k: "1" for k in _experiments_module().WORKER_THREAD_VARS}}
    rank = {name: k for k, name in enumerate(RUN_ORDER)}
    paths = sorted(EXAMPLES, key=lambda p: rank.get(p.stem, len(rank)))

    def run(path: Path):
        root = tmp_path_factory.mktemp(path.stem)
        proc = subprocess.run([sys.executable, str(path), "--quick", "-o", str(root / "out")], env=env,
                              cwd=EG.parent, capture_output=True, text=True, check=False)
        return path.name, (_load(path), root / "out", proc.returncode, proc.stdout + proc.stderr)

    with ThreadPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
        return dict(pool.map(run, paths))


def test_there_are_examples():
    assert EXAMPLES, f"no examples in {EG}"
    assert set(EXPECTED) <= {p.name for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_quick(path, runs):
    module, out, status, output = runs[path.name]
    assert module.__doc__, f"{path.name} has no docstring"
    assert status == 0, f"{path.name} exited with {status}:\n" + "\n".join(output.splitlines()[-LOG_TAIL:])
    for name in EXPECTED.get(path.name, ()):
        assert (out / name).is_file(), f"{path.name} did not write {name}"
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == PNG_MAGIC
    assert not list(out.glob(".*")), "atomic writes left temporary files"


def test_charge_and_field_json(runs):
    """The figures in field.json are there and sane."""
    module, out, _, _ = runs["01_charge_and_field.py"]
    record = json.loads((out / "field.json").read_text())
    assert record["object"] == "spray_bottle"
    assert record["triangles"] > 1000
    assert 0.05 < record["capacitance"] < 0.1  # [m]; between the inscribed and circumscribed spheres
    assert record["residual"] < 1e-8
    assert record["solve_seconds"] > 0 and record["bake_seconds"] > 0
    assert record["bake_from_cache"] is False
    assert set(record["bake_stages"]) >= {"potential and field", "far directions", "projections"}
    assert record["grid_shape"] == [module.QUICK.resolution] * 3
    assert 0 < record["near_cells"] < (module.QUICK.resolution - 1) ** 3
    assert record["saddles"] >= 0
    acc = record["accuracy"]
    assert acc["points"] == module.ACCURACY_POINTS and 0 < acc["interpolated_points"] <= acc["points"]
    for key in ("potential_rel_error_median", "field_rel_error_median", "uv_angle_error_median_rad"):
        assert math.isfinite(acc[key]) and 0 <= acc[key]
    assert acc["potential_rel_error_median"] < 1e-2
    assert acc["field_rel_error_median"] < 0.1
    assert acc["uv_angle_error_median_rad"] < 0.05


@pytest.mark.parametrize("name", ["02_three_hands", "04_sphere_styles"])
def test_reports_hold_the_runs_numbers(name, runs):
    """The report's table is computed from its trials (never typed in), and every trial was verified."""
    _, out, _, _ = runs[f"{name}.py"]
    data = json.loads((out / "report.json").read_text())
    assert data["trials"] and data["table"]
    for row in data["table"]:
        trials = [t for t in data["trials"] if t["experiment"] == row["experiment"] and t["method"] == row["method"]]
        assert row["trials"] == len(trials)
        assert math.isclose(row["success_rate"], sum(t["success"] for t in trials) / len(trials))
        lo, hi = row["success_ci95"]
        assert 0.0 <= lo <= row["success_rate"] <= hi <= 1.0
        assert all("verify" in t and t["reason"] for t in trials)
        palms = [t["final_palm_uv_error_rad"] for t in trials]  # every hand here has a palm centre: never None
        assert all(0.0 <= e <= math.pi for e in palms)
        assert math.isclose(row["final_palm_uv_error_median_rad"], statistics.median(palms))
    text = (out / "report.md").read_text()
    assert all(row["experiment"] in text for row in data["table"])
    failed = [t for t in data["trials"] if t["method"] == "electrostatic" and not t["success"]]
    assert ("## Failed trials" in text) == bool(failed)
    assert all(t["reason"] in text for t in failed)
    assert all(w in text for t in data["trials"] for w in t["warnings"])


def test_the_obstacle_styles_plan_with_their_own_tasks(runs):
    """Around the obstacle the force-closure ("stable") style's grasp posture carries the force-closure and squeeze
    tasks; the precision style's has force closure without the squeeze."""
    _, out, _, _ = runs["05_obstacle.py"]
    data = json.loads((out / "report.json").read_text())
    costs = {t["experiment"]: t["planner"]["grasp_pose"]["task_costs"] for t in data["trials"]
             if t["method"] == "electrostatic"}
    stable = next(v for k, v in costs.items() if "force closure" in k)
    precision = next(v for k, v in costs.items() if "precision" in k)
    assert {"force_closure", "squeeze"} <= set(stable)
    assert "force_closure" in precision and "squeeze" not in precision


def _experiments_module():
    if str(EG) not in sys.path:
        sys.path.insert(0, str(EG))
    import _experiments

    return _experiments


# Newcombe (1998), "Two-sided confidence intervals for the single proportion: comparison of seven methods",
# Statistics in Medicine 17, 857-872, Table II, method 3 (Wilson score, no continuity correction), 95 %.
NEWCOMBE_WILSON = [((81, 263), (0.2553, 0.3662)), ((15, 148), (0.0624, 0.1605)), ((0, 20), (0.0, 0.1611)),
                   ((1, 29), (0.0061, 0.1718))]


@pytest.mark.parametrize(("counts", "expected"), NEWCOMBE_WILSON)
def test_wilson_interval_matches_newcombe(counts, expected):
    lo, hi = _experiments_module().wilson_interval(*counts)
    assert lo == pytest.approx(expected[0], abs=5e-5) and hi == pytest.approx(expected[1], abs=5e-5)


def test_wilson_interval_properties_and_coverage():
    """Within [0, 1], around the observed rate, mirror-symmetric in successes and failures; averaged over the
    true rate its exact binomial coverage is close to the nominal 95 % (Newcombe: mean coverage 0.95)."""
    wilson = _experiments_module().wilson_interval
    for n in (1, 2, 5, 10, 37):
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0 and hi - lo > 0
            mlo, mhi = wilson(n - k, n)
            assert lo == pytest.approx(1.0 - mhi, abs=1e-12) and hi == pytest.approx(1.0 - mlo, abs=1e-12)
    n = 10
    intervals = [wilson(k, n) for k in range(n + 1)]
    rates = [(i + 0.5) / 1000 for i in range(1000)]
    coverage = [sum(math.comb(n, k) * p**k * (1 - p) ** (n - k) for k, (lo, hi) in enumerate(intervals)
                    if lo <= p <= hi) for p in rates]
    assert 0.94 < sum(coverage) / len(coverage) < 0.97
    for bad in ((11, 10), (-1, 10), (0, 0), (1.5, 3)):
        with pytest.raises(ValueError, match="wilson_interval"):
            wilson(*bad)


def test_trial_warnings_go_into_the_record(tmp_path):
    """A pool worker's warnings land in its trial's record (and so in the report), not on the shared stderr:
    a trial that cannot run (no such robot) is a failed row whose warnings say why."""
    import logging

    x = _experiments_module()
    exp = x.Experiment("broken", "spray_bottle", "no_such_robot", methods=("electrostatic",))
    root = logging.getLogger()
    before = list(root.handlers)
    rec = x._worker((tmp_path, True, tmp_path / "cache", exp, "electrostatic", 0, False))
    assert rec["success"] is False and rec["reason"].startswith("error:")
    assert any("trial broken / electrostatic / 0 failed" in w for w in rec["warnings"])
    assert root.handlers == before  # the worker's handlers are gone again
    md, _ = x.write_report(tmp_path, [rec], {"seeds": 1})
    assert "## Warnings" in md.read_text() and "trial broken" in md.read_text()


def test_each_field_the_trials_use_is_baked_once_by_its_first_user():
    """The bake step before the trials: one job per distinct field, each keyed as the trials look it up (a field
    baked under another key would be charged and baked again by every worker's first trial)."""
    ex = _experiments_module()
    owners = ex._field_owners(ex.EXPERIMENTS)
    keys = [ex.target_field_key(e) if target else ex.session_field_key(e) for e, target in owners]
    used = {k for e in ex.EXPERIMENTS for k in (ex.session_field_key(e), ex.target_field_key(e))}
    assert len(keys) == len(set(keys)) and set(keys) == used
    # the grasped objects (the spray bottle's session, the can, the sphere) and each session's own (its encoding)
    assert {"soda_can", "sphere", "session:spray_bottle"} <= used
    for e in ex.EXPERIMENTS:
        assert ex.target_field_key(e) == (e.target or ex.session_field_key(e))
