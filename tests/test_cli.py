"""The ``electrograsp`` command line, run in-process through ``electrograsp.cli.main``."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from electrograsp.cli import EXIT_ERROR, main, numbers_as_positionals
from electrograsp.cli.demo import example_path
from electrograsp.electrostatics import BakedField

#: Radius of the default sphere [m]; C / (4 pi eps0) of a sphere equals its radius.
SPHERE_RADIUS = 0.04
#: The icosphere is slightly inside the sphere (0.2 % less volume), so its capacitance is ~8e-4 low.
CAPACITANCE_RTOL = 1e-3
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache folder for the module, so each object is solved once."""
    return str(tmp_path_factory.mktemp("cache"))


def test_solve_json_sphere_capacitance(cache, capsys):
    assert main(["field", "solve", "sphere", "--json", "--cache", cache]) == 0
    record = json.loads(capsys.readouterr().out)
    assert set(record) == {"object", "triangles", "capacitance", "residual", "method", "seconds"}
    assert record["object"] == "sphere"
    assert record["triangles"] == 5120
    assert record["capacitance"] == pytest.approx(SPHERE_RADIUS, rel=CAPACITANCE_RTOL)
    assert record["residual"] < 1e-8
    assert record["method"] in ("direct", "iterative")
    assert record["seconds"] >= 0


def test_solve_text_output(cache, capsys):
    assert main(["field", "solve", "sphere", "--cache", cache]) == 0
    fields = dict(line.split(maxsplit=1) for line in capsys.readouterr().out.splitlines())
    assert fields["object"] == "sphere" and fields["triangles"] == "5120"
    assert float(fields["capacitance"].split()[0]) == pytest.approx(SPHERE_RADIUS, rel=CAPACITANCE_RTOL)


def test_unknown_object_is_one_clean_error_line(capsys):
    assert main(["field", "solve", "no_such_object", "--no-cache"]) == EXIT_ERROR
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith("error: ") and "\n" not in err
    assert "no_such_object" in err and "spray_bottle" in err and "sphere" in err
    assert "Traceback" not in captured.err and captured.out == ""


def test_bad_resolution_fails_before_the_solve(capsys):
    assert main(["field", "bake", "cube", "--resolution", "3", "--no-cache"]) == EXIT_ERROR
    assert "resolution" in capsys.readouterr().err


def test_bake_writes_a_loadable_field(cache, tmp_path, capsys):
    out = tmp_path / "x.npz"
    assert main(["field", "bake", "cube", "--resolution", "12", "-o", str(out), "--json", "--cache", cache]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["grid_shape"] == [12, 12, 12] and record["output"] == str(out)
    assert record["seconds"] > 0 and record["near_cells"] > 0
    baked = BakedField.load(out)
    assert baked.shape.tolist() == [12, 12, 12]
    assert baked.capacitance == pytest.approx(record["capacitance"], rel=1e-12)


def test_render_writes_a_png(cache, tmp_path, capsys):
    out = tmp_path / "x.png"
    assert main(["field", "render", "sphere", "-o", str(out), "--lines", "8", "--cache", cache]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert str(out) in capsys.readouterr().out
    assert not list(tmp_path.glob(".*.tmp")), "atomic write left a temporary file"


def test_render_refuses_unknown_suffix(tmp_path, capsys):
    assert main(["field", "render", "sphere", "-o", str(tmp_path / "x.jpeg"), "--no-cache"]) == EXIT_ERROR
    assert ".png" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["field", "bake", "--help"]])
def test_help_and_version_exit_zero(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    assert "electrograsp" in capsys.readouterr().out


def test_missing_subcommand_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["field"])
    assert exc.value.code == 2


def test_demo_finds_its_example():
    path = example_path()
    assert path.is_file() and path.name == "01_charge_and_field.py"


@given(st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False))
def test_negative_numbers_in_exponent_form_reach_the_parser_as_numbers(x):
    """argparse reads "-1e-3" as an option; the command line rewrites such a token in positional notation, the
    same value exactly, and leaves options, "--" and what follows it alone."""
    import argparse

    tokens = numbers_as_positionals(["--values", repr(x), f"{x:e}", "--", repr(x)])
    parser = argparse.ArgumentParser()
    parser.add_argument("--values", type=float, nargs=2)
    parser.add_argument("rest", nargs="*")
    args = parser.parse_args(tokens)
    assert args.values == [x, float(f"{x:e}")]
    assert tokens[3:] == ["--", repr(x)]
    assert numbers_as_positionals(["-v", "--json", "-inf", "-3"]) == ["-v", "--json", "-inf", "-3"]
