"""``run_rollout`` and ``bigend rollout``: one episode to files, bookkeeping against the
env's closed forms, reproducibility and argument errors."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from agents.rollout import COLUMNS, NO_FAILURE, add_rollout_parser, cmd_rollout, run_rollout
from simulator._cli_common import _Parser

from .conftest import COARSE, NOMINAL_UNIT

PENALTY_KWH = 20000.0  # EnvPhysics.failure_penalty_kwh default (v1)
STEP_H = 25.0  # EnvPhysics.hours_per_step default (v1) [h]


@pytest.fixture(scope="module")
def harsh_run(coarse_env, tmp_path_factory):
    """Harsh operation of the nominal unit to failure (about 23 steps, 560 h), written out."""
    out = tmp_path_factory.mktemp("rollout_harsh")
    df = run_rollout(
        "harsh", seed=11, out_dir=out, max_steps=400, progress=False, options=NOMINAL_UNIT, **COARSE
    )
    return df, out


def test_files_have_the_columns_and_no_nan(harsh_run):
    """trajectory.csv has exactly COLUMNS and reads back with no NaN (pandas' default
    NA parsing: the no-failure rows say 'none', not an empty cell) and equal to the
    returned frame; trajectory.png is a PNG; summary.json is strict JSON."""
    df, out = harsh_run
    csv = pd.read_csv(out / "trajectory.csv")
    assert tuple(csv.columns) == COLUMNS
    assert not csv.isna().any().any()
    pd.testing.assert_frame_equal(csv, df, check_exact=False, rtol=1e-12)
    png = (out / "trajectory.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    summ = json.loads((out / "summary.json").read_text())
    for k in (
        "policy",
        "seed",
        "life_h",
        "failure",
        "return_kwh",
        "energy_kwh",
        "unit",
        "physics",
        "clearance_limit_um",
        "steps",
    ):
        assert k in summ
    assert not list(out.glob(".tmp*")) and not list(out.glob("*.tmp*"))


def test_trajectory_bookkeeping(harsh_run):
    """Against the env's closed forms: clearance never decreases (wear only removes
    material); one step is 25 service hours, the failing step ends at the crossing time
    (v1: no step overshoots a limit, so the final clearance is at most the 2.5x service
    limit); energy = T * omega * t (110 N m * 3000 rpm * pi/30 * 25 h = 864 kWh a full
    step); reward = energy, less the 20,000 kWh penalty on the failing step only; the
    nominal unit at the harsh set-point wears through its 0.25 mm lining first; the run
    ends on its first terminal row; the summary agrees with the table (1e-9 relative)."""
    df, out = harsh_run
    assert np.all(np.diff(df["clearance_um"].to_numpy()) >= 0.0)
    assert np.all(np.diff(df["wear_volume_mm3"].to_numpy()) >= 0.0)
    h = df["operating_hours"].to_numpy()
    assert np.array_equal(h[:-1], df["step"].to_numpy()[:-1] * STEP_H)
    assert STEP_H * (len(df) - 2) < h[-1] <= STEP_H * (len(df) - 1)
    p_kw = 110.0 * 3000.0 * math.pi / 30.0 / 1000.0
    assert df["energy_kwh"].iloc[1:].to_numpy() == pytest.approx(p_kw * np.diff(h), rel=1e-9)
    assert df["reward"].iloc[0] == 0.0 and df["energy_kwh"].iloc[0] == 0.0
    pen = np.where(df["terminated"], PENALTY_KWH, 0.0)
    assert df["reward"].to_numpy() == pytest.approx(df["energy_kwh"] - pen, rel=1e-12)
    ends = (df["terminated"] | df["truncated"]).to_numpy()
    assert ends[-1] and not ends[:-1].any()
    assert df["failure"].iloc[-1] == "lining_wear_through"
    assert (df["failure"].iloc[:-1] == NO_FAILURE).all()
    assert df["event_state"].iloc[0] == 1.0 and df["event_state"].iloc[-1] == 0.0
    assert np.all(np.diff(df["event_state"].to_numpy()) <= 0.0)
    summ = json.loads((out / "summary.json").read_text())
    assert summ["steps"] == len(df) - 1
    assert summ["life_h"] == df["operating_hours"].iloc[-1]
    assert summ["return_kwh"] == pytest.approx(df["reward"].sum(), rel=1e-9)
    assert summ["energy_kwh"] == pytest.approx(df["energy_kwh"].sum(), rel=1e-9)
    assert summ["failure"] == "lining_wear_through" and summ["terminated"]
    assert summ["clearance_final_um"] <= summ["clearance_limit_um"] * (1.0 + 1e-9)


def test_time_limit_truncates(coarse_env):
    """A gentle unit outlives max_steps: the TimeLimit of gym.make truncates exactly
    there, nothing terminates, and the summary reports no failure (null)."""
    df = run_rollout("gentle", seed=0, max_steps=30, progress=False, **COARSE)
    assert len(df) == 31
    assert df["truncated"].iloc[-1] and not df["terminated"].any()
    assert (df["failure"] == NO_FAILURE).all()
    assert (df["speed_rpm"].iloc[1:] == 1500.0).all() and (df["load_nm"].iloc[1:] == 50.0).all()


@pytest.mark.parametrize("policy", ["random", "threshold"])
def test_same_seed_same_trajectory(coarse_env, policy):
    """The unit, the feature noise and the random policy's actions all derive from the
    seed: two runs are identical, another seed differs."""
    a = run_rollout(policy, seed=4, max_steps=40, progress=False, **COARSE)
    b = run_rollout(policy, seed=4, max_steps=40, progress=False, **COARSE)
    c = run_rollout(policy, seed=5, max_steps=40, progress=False, **COARSE)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert not a["knock_ratio"].equals(c["knock_ratio"])


def test_a_callable_policy_is_accepted(coarse_env):
    """Any ``policy(obs, info)`` runs (e.g. a trained agent); it sees each step's info."""
    seen = []

    def pol(obs, info):
        seen.append(info["operating_hours"])
        return np.zeros(2, np.float32)

    df = run_rollout(pol, seed=0, max_steps=5, progress=False, **COARSE)
    assert seen == [0.0, 25.0, 50.0, 75.0, 100.0]  # 25 h steps
    assert (df["speed_rpm"].iloc[1:] == 2250.0).all()


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        ({"policy": "nope"}, r"policy='nope' is not allowed.*constant"),
        ({"fidelity": "medium"}, r"fidelity='medium' is not allowed.*full.*surrogate"),
        ({"surrogate_grid": "fine"}, r"surrogate_grid='fine' is not allowed.*coarse"),
        ({"seed": -1}, r"seed=-1 is out of range"),
        ({"seed": 1.5}, r"seed must be an integer"),
        ({"max_steps": 0}, r"max_steps=0 is out of range"),
        ({"speed_rpm": 6000.0}, r"speed_rpm=6000.0 rpm is out of range.*1500\.0, 3000\.0"),
        ({"policy": "threshold", "knock_threshold": -1.0}, r"threshold=-1.0 is out of range"),
    ],
)
def test_bad_arguments_raise_clear_errors(coarse_env, kw, pattern):
    """run_rollout names the bad argument, its value and the allowed values."""
    args = {"surrogate_grid": "coarse", "max_steps": 3, "progress": False, **kw}
    with pytest.raises(ValueError, match=pattern):
        run_rollout(**args)


def _parser():
    ap = _Parser(prog="bigend")
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    add_rollout_parser(sub)
    return ap


def test_cli_runs_and_prints_a_summary(coarse_env, tmp_path, capsys):
    """``bigend rollout`` parses its options into run_rollout's arguments, writes the
    three files and prints one JSON line."""
    a = _parser().parse_args(
        [
            "rollout",
            "--policy",
            "constant",
            "--speed-rpm",
            "2000",
            "--load-nm",
            "60",
            "--seed",
            "2",
            "--max-steps",
            "12",
            "--surrogate-grid",
            "coarse",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert a.func is cmd_rollout
    assert cmd_rollout(a) == 0
    line = capsys.readouterr().out.splitlines()[0]
    out = json.loads(line)
    assert out["steps"] == 12 and out["failure"] is None
    assert out["energy_kwh"] == pytest.approx(
        12 * STEP_H * 60 * 2000 * math.pi / 30 / 1000, abs=1e-3
    )
    assert {p.name for p in tmp_path.iterdir()} == {
        "trajectory.csv",
        "trajectory.png",
        "summary.json",
    }


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--speed-rpm", "5000"], "--speed-rpm=5000 is out of range; allowed [1500.0, 3000.0]"),
        (["--load-nm", "abc"], "--load-nm must be a number, got 'abc'"),
        (["--seed", "-3"], "--seed=-3 is out of range"),
        (["--max-steps", "0"], "--max-steps=0 is out of range"),
        (["--policy", "smart"], "argument --policy: invalid choice: 'smart'"),
        (["--fidelity", "x"], "argument --fidelity: invalid choice"),
        (["--knock-threshold", "0"], "--knock-threshold=0 is out of range"),
    ],
)
def test_cli_bad_arguments_exit_2_naming_them(argv, needle, capsys):
    """Bad options exit with status 2 and one message that names the option and the
    allowed range (the CLI's convention)."""
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["rollout", *argv])
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err


@pytest.mark.slow
def test_full_fidelity_rollout_runs(tmp_path):
    """fidelity='full' (the simulator every step) goes through the same bookkeeping:
    three harsh steps, finite columns, clearance growing. Slow: the first call compiles
    the coupled dynamics unless numba's cache is warm."""
    df = run_rollout(
        "harsh", seed=0, fidelity="full", max_steps=3, out_dir=tmp_path, progress=False
    )
    assert len(df) == 4 and df["truncated"].iloc[-1]
    assert not df.drop(columns=["failure"]).isna().any().any()
    assert np.all(np.diff(df["clearance_um"].to_numpy()) > 0.0)
    assert (tmp_path / "trajectory.png").is_file()
