"""``electrograsp transfer SESSION ... -o plan.npz``, then ``electrograsp verify plan.npz --json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from electrograsp.cli import EXIT_ERROR, main
from electrograsp.transfer import load_plan

SESSION = Path(__file__).resolve().parents[1] / "eg" / "data" / "sessions" / "sphere_two_finger"


def _transfer(tmp_path, capsys, monkeypatch, *options: str):
    """``electrograsp transfer SESSION --robot lwr4_sdh OPTIONS`` on a short, coarse plan (a fresh cache):
    (the plan file's path, its JSON summary, the plan loaded)."""
    monkeypatch.setenv("ELECTROGRASP_CACHE", str(tmp_path / "cache"))
    plan_path = tmp_path / "plan.npz"
    assert main(["transfer", str(SESSION), "--robot", "lwr4_sdh", *options, "--steps", "20", "--resolution", "24",
                 "-o", str(plan_path), "--json", "-q"]) == 0
    return plan_path, json.loads(capsys.readouterr().out), load_plan(plan_path)


def test_transfer_then_verify(tmp_path, capsys, monkeypatch):
    plan_path, summary, plan = _transfer(tmp_path, capsys, monkeypatch, "--profile", "two_finger")
    assert summary["robot"] == "lwr4_sdh" and plan.q.shape == (21, 14)
    assert plan.object_mesh is not None and plan.smooth_q is not None
    assert np.isfinite(summary["final_uv_error_median_rad"])
    status = main(["verify", str(plan_path), "--json"])
    result = json.loads(capsys.readouterr().out)
    assert status in (0, 1) and (status == 0) == result["success"]  # exit status says success or failure
    assert result["robot"] == "lwr4_sdh" and "displacement" in result and result["reason"]


def test_transfer_onto_another_object(tmp_path, capsys, monkeypatch):
    """The issue's contract: ``electrograsp transfer SESSION --robot lwr4_sdh --object soda_can -o plan.npz``. The
    sphere session's grasp is planned on the can, which stands where the sphere stood; the sphere's fingertips
    do not have their targets' coordinates in the can's field, so the grasp is also solved from the located
    start."""
    from electrograsp.objects import named
    from electrograsp.transfer.plan import LOCATED_APART

    _, summary, plan = _transfer(tmp_path, capsys, monkeypatch, "--object", "soda_can")
    assert summary["target"] == plan.target == "soda_can" and summary["object"] == "sphere"
    assert np.allclose(plan.object_mesh.bounds, named("soda_can").bounds)
    grasp = summary["aico"]["grasp_pose"]
    assert grasp["located_apart_rad"] > LOCATED_APART and len(grasp["start_costs"]) >= 3
    assert np.isfinite(summary["final_uv_error_median_rad"])


def test_verify_refuses_a_file_that_is_not_a_plan(tmp_path, capsys):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    assert main(["verify", str(bad)]) == EXIT_ERROR
    assert "not a transfer plan" in capsys.readouterr().err
