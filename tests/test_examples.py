"""Every numbered example in ``eg/`` runs headless with ``--quick`` and writes what it promises."""

from __future__ import annotations

import importlib.util
import json
import math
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


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Run each example once with ``--quick`` (its own empty cache): name -> (module, output folder)."""
    done = {}
    for path in EXAMPLES:
        root = tmp_path_factory.mktemp(path.stem)
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("ELECTROGRASP_CACHE", str(root / "cache"))
            module = _load(path)
            status = module.main(["--quick", "-o", str(root / "out")])
        done[path.name] = (module, root / "out", status)
    return done


def test_there_are_examples():
    assert EXAMPLES, f"no examples in {EG}"
    assert set(EXPECTED) <= {p.name for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_quick(path, runs):
    module, out, status = runs[path.name]
    assert module.__doc__, f"{path.name} has no docstring"
    assert status in (0, None)
    for name in EXPECTED.get(path.name, ()):
        assert (out / name).is_file(), f"{path.name} did not write {name}"
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == PNG_MAGIC
    assert not list(out.glob(".*")), "atomic writes left temporary files"


def test_charge_and_field_json(runs):
    """The figures in field.json are there and sane."""
    module, out, _ = runs["01_charge_and_field.py"]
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
    _, out, _ = runs[f"{name}.py"]
    data = json.loads((out / "report.json").read_text())
    assert data["trials"] and data["table"]
    for row in data["table"]:
        trials = [t for t in data["trials"] if t["experiment"] == row["experiment"] and t["method"] == row["method"]]
        assert row["trials"] == len(trials)
        assert math.isclose(row["success_rate"], sum(t["success"] for t in trials) / len(trials))
        assert all("verify" in t and t["reason"] for t in trials)
    text = (out / "report.md").read_text()
    assert all(row["experiment"] in text for row in data["table"])
