"""Dry runs end to end on loopback: a short smoothed plan over FRI (mock KRC process) and CAN (mock hand)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.cli import main
from electrograsp.planning import Limits, smooth
from electrograsp.transfer import Encoding, TransferPlan
from hil.runner import DryRunConfig, dry_run, replay

#: A slow FRI cycle (50 ms; friOpen allows up to 100) keeps the test robust on a loaded 2-core machine, where
#: the mock hand's threads share the interpreter with our remote and the mock KRC a core with the test run
#: (the benchmark measures 1 ms).
CYCLE_S = 0.05
#: The mock KRL program starts at OK quality (a real one waits for PERFECT, which stalls of this VM can delay
#: past the start timeout).
WAIT = "ok"
#: Dry runs a test repeats when the KRC left CMD for link quality (the machine stalled the loopback).
STALL_ATTEMPTS = 3


def _encoding(t: np.ndarray, names: tuple[str, ...]) -> Encoding:
    s, p = len(t), len(names)
    return Encoding(t, names, np.zeros((s, p, 3)), np.zeros((s, p, 3)), np.zeros(s), np.zeros((s, 3)),
                    np.zeros((s, p), bool))


@pytest.fixture(scope="module", params=["lwr4_sdh", "lwr4_metamorphic"])
def plan_file(request, tmp_path_factory):
    """A 1-2 s plan: the arm turns its first joint by 0.1 rad, the hand closes a little."""
    model = robots.load(request.param)
    goal = model.home.copy()
    goal[0] += 0.1
    hand = [j for j, n in enumerate(model.actuated) if not n.startswith("lwr4_")]
    goal[hand] = np.clip(goal[hand] + 0.15, model.lower[hand], model.upper[hand])
    knots = np.stack([model.home, 0.5 * (model.home + goal), goal])
    traj = smooth(knots, Limits.from_model(model, scale=0.5), cycle=0.001)
    t = np.array([0.0, 1.0, 2.0])
    plan = TransferPlan(model.name, "test", "none", t, knots, knots, np.eye(4), (), _encoding(t, ()),
                        _encoding(t, ()), {}, np.asarray(traj.t), np.asarray(traj.q))
    path = tmp_path_factory.mktemp("plan") / "plan.npz"
    plan.save(path)
    return path, model


def test_dry_run_streams_arm_and_hand_and_records_everything(plan_file, tmp_path):
    path, model = plan_file
    for attempt in range(STALL_ATTEMPTS):  # a stalled machine drops the KRC's quality: run again, afresh
        out = tmp_path / f"attempt{attempt}"
        report = dry_run(path, out, DryRunConfig(robot=model.name, cycle_s=CYCLE_S, mock_wait_quality=WAIT))
        if not (report.arm_status == "krc_left_cmd" and "quality" in report.arm_reason):
            break
    tmp_path = out
    assert report.ok, (report.arm_reason, report.hand_reason)
    fri = report.stats["fri"]
    from electrograsp.transfer import load_plan

    duration = float(load_plan(path).smooth_t[-1])
    assert fri["cycles_in_cmd"] >= 0.95 * duration / CYCLE_S  # the whole plan was commanded
    assert report.stats["arm_tracking_error_rad"]["max"] < 0.05  # the servo model lags but follows
    assert report.stats["hand"]["cycles"] > 10
    assert report.stats["hand"]["tracking_error_rad"]["final"] < 0.05  # the hand reached the plan's end
    for key in ("fri_records", "fri_pcap", "hand_blf", "plot"):
        assert (tmp_path / report.files[key].split("/")[-1]).exists()
    back = replay(tmp_path)
    assert back["fri_cycles"] == fri["cycles"] and back["can_frames"] > 0
    if model.name == "lwr4_sdh":
        assert set(back["can_ids"]) == {"0x2a", "0x2b"}  # SDH ASCII over CAN ids 42 and 43


def test_dry_run_and_replay_from_the_command_line(plan_file, tmp_path, capsys):
    path, model = plan_file
    if model.name != "lwr4_sdh":
        pytest.skip("one robot is enough for the command line")
    for attempt in range(STALL_ATTEMPTS):  # a stalled machine drops the KRC's quality: run again, afresh
        out = tmp_path / f"run{attempt}"
        status = main(["hil", "dry-run", str(path), "--cycle-ms", str(1e3 * CYCLE_S), "--mock-wait-quality", WAIT,
                       "-o", str(out), "--json"])
        data = json.loads(capsys.readouterr().out)
        if not (data.get("arm_status") == "krc_left_cmd" and "quality" in str(data.get("arm_reason"))):
            break
    assert status == 0 and data["ok"]
    assert main(["hil", "replay", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["fri_cycles"] == data["stats"]["fri"]["cycles"]


def test_bad_configs_are_refused():
    from electrograsp.errors import ConfigError

    with pytest.raises(ConfigError, match="cycle_s"):
        DryRunConfig(cycle_s=0.0001)
    with pytest.raises(ConfigError, match="handshake"):
        DryRunConfig(handshake="telnet")


def test_a_hand_that_stops_answering_holds_the_arm(plan_file, tmp_path, monkeypatch):
    """The watchdog path: the hand's stream fails mid-plan -> the FRI remote's e-stop -> a safe hold."""
    import hil.runner as runner

    path, model = plan_file
    if model.name != "lwr4_sdh":
        pytest.skip("one hand is enough")
    original = runner._Hand.run

    def failing(self, device, order):
        self.start.wait(timeout=30.0)
        self.failed = "ReplyTimeoutError: the hand did not answer (injected)"

    monkeypatch.setattr(runner._Hand, "run", failing)
    report = dry_run(path, tmp_path, DryRunConfig(robot=model.name, cycle_s=CYCLE_S, mock_wait_quality=WAIT))
    monkeypatch.setattr(runner._Hand, "run", original)
    assert not report.ok and not report.hand_ok and "injected" in report.hand_reason
    assert report.arm_status == "safety_hold"
    # held, never a jump: the commanded positions move less per cycle than the velocity limit allows
    from hil.fri import load_records

    rec = load_records(tmp_path / "fri_records.npz")[0]
    step = np.abs(np.diff(rec["commanded"], axis=0)).max()
    assert step <= robots.load("kuka_lwr4").velocity.max() * CYCLE_S * 1.05


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(min_value=-3.2, max_value=3.2, allow_nan=False, allow_subnormal=True), min_size=7,
                max_size=7))
def test_the_mock_krc_process_gets_the_plans_start_exactly(initial):
    """The dry run starts ``electrograsp hil mock-lwr4 --initial Q...`` at the plan's first arm posture, each value
    written as repr gives it. In exponent form a tiny negative joint value (a plan's A7 = -9.955e-18 rad) reads to
    argparse as an option: the child died and the remote waited for it. The command line reads every value back
    exactly (``numbers_as_positionals``)."""
    from electrograsp.cli import build_parser, numbers_as_positionals

    argv = ["hil", "mock-lwr4", "--remote", "127.0.0.1:49938", "--initial", *[repr(float(x)) for x in initial]]
    assert build_parser().parse_args(numbers_as_positionals(argv)).initial == [float(x) for x in initial]


def test_a_mock_krc_process_that_died_is_named_in_the_failure():
    """A child that exited with an error is reported with its status and its last line on stderr; a running or
    cleanly ended one is not."""
    import subprocess
    import sys

    from hil.runner import _process_failure

    assert _process_failure(None) == ""
    dead = subprocess.Popen([sys.executable, "-c", "import sys; sys.exit('error: bad --initial')"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    dead.wait(timeout=30)
    assert _process_failure(dead) == "the mock KRC process exited with status 1: error: bad --initial"
    fine = subprocess.Popen([sys.executable, "-c", "pass"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    fine.wait(timeout=30)
    assert _process_failure(fine) == ""
