"""``electrograsp capture synth|ingest|inspect`` end to end through the command line (markers only)."""

from __future__ import annotations

import json

import numpy as np

from electrograsp.cli import EXIT_ERROR, main
from electrograsp.objects import named


def test_synth_ingest_inspect(tmp_path, capsys):
    cap = tmp_path / "cap"
    assert main(["capture", "synth", "--grasp", "sphere_two_finger", "--reach", "0.4", "--no-depth", "-o", str(cap),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "liberty.bin" in out["files"] and "calibration.json" in out["files"]
    truth = np.load(cap / "truth.npz")
    mesh = named("sphere")
    mesh.apply_transform(truth["world_from_object"])
    mesh_path = tmp_path / "sphere_world.ply"
    mesh.export(mesh_path)
    sess = tmp_path / "sess"
    assert main(["capture", "ingest", "--polhemus", str(cap / "liberty.bin"), "--object-mesh", str(mesh_path),
                 "-o", str(sess), "-q", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["object"] == "sphere" and summary["frames"] == len(truth["t"])
    assert summary["fit"]["position_residual_median_m"] < 3e-3
    png = tmp_path / "tracks.png"
    assert main(["capture", "inspect", str(sess), "--json", "--plot", str(png)]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["frames"] == summary["frames"] and png.stat().st_size > 10_000
    assert (sess / "raw" / "liberty.bin").exists()


def test_ingest_without_an_object_is_a_clear_error(tmp_path, capsys):
    assert main(["capture", "ingest", "--polhemus", str(tmp_path / "x.bin"), "-o", str(tmp_path / "s")]) == EXIT_ERROR
    assert "--depth" in capsys.readouterr().err
