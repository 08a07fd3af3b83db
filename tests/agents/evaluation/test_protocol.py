"""The protocol end to end on a small scale (coarse surrogate, a PPO run of the shared
fixture, 8 held-out units): the files, summary.json's contract (issue 15), the
aggregation against its definitions, and the CLI's argument errors."""

import json

import numpy as np
import pandas as pd
import pytest

from agents.evaluation.cli import add_evaluate_parser
from agents.evaluation.protocol import HELD_OUT_SEED_START, run_protocol
from agents.evaluation.stats import iqm
from simulator._cli_common import _Parser
from tests.agents.conftest import COARSE

from .conftest import ENV_V1


@pytest.fixture(scope="module")
def protocol_out(trained_run, tmp_path_factory):
    from agents.evaluation.baselines import SetpointGrid

    out = tmp_path_factory.mktemp("protocol")
    summary = run_protocol(
        [trained_run],
        n_units=8,
        out_dir=out,
        env_id=ENV_V1,
        env_kwargs={**COARSE, "max_episode_steps": 200},
        n_train_units=6,
        grid=SetpointGrid(2, 2),
        thresholds=(1.5,),
        threshold_grid=SetpointGrid(2, 1),
        n_trajectories=1,
        n_boot=300,
    )
    return out, summary


def test_outputs_and_summary_contract(protocol_out):
    """summary.json maps each policy to the keys the issue names; the agent has its
    improvement CI (a pair) and fidelity; the figures and tables exist."""
    out, summary = protocol_out
    assert json.loads((out / "summary.json").read_text()) == summary
    assert set(summary) == {"best_constant", "threshold", "oracle", "random", "ppo"}
    for name, s in summary.items():
        for k in ("iqm_energy_kwh", "iqm_energy_ci95", "failure_rate", "n_units", "n_seeds"):
            assert k in s, (name, k)
        lo, hi = s["iqm_energy_ci95"]
        assert lo <= s["iqm_energy_kwh"] <= hi and s["n_units"] == 8
    assert len(summary["ppo"]["improvement_vs_best_constant_ci95"]) == 2
    assert summary["ppo"]["fidelity"] == "surrogate"
    for f in ("kpi.csv", "kpi.json", "kpi.md", "units.csv", "protocol.json", "baselines.json"):
        assert (out / f).is_file(), f
    figs = {p.name for p in (out / "figures").glob("*.png")}
    assert {"learning_curves.png", "scatter_ppo_vs_best_constant.png"} <= figs
    assert f"trajectories_unit{HELD_OUT_SEED_START}.png" in figs


def test_aggregates_follow_definitions(protocol_out):
    """From units.csv: IQM energy is the trimmed mean of the per-unit energies, the
    failure rate the share failed, the improvement IQM(agent) - IQM(best constant); the
    oracle is at least the best constant on every unit (its grid contains it)."""
    out, summary = protocol_out
    u = pd.read_csv(out / "units.csv")
    assert sorted(u["unit_seed"].unique()) == list(
        range(HELD_OUT_SEED_START, HELD_OUT_SEED_START + 8)
    )
    for name in summary:
        e = u[u.policy == name]["energy_kwh"].to_numpy()
        assert summary[name]["iqm_energy_kwh"] == pytest.approx(iqm(e), rel=1e-12)
        assert summary[name]["failure_rate"] == pytest.approx(u[u.policy == name]["failed"].mean())
    d = iqm(u[u.policy == "ppo"]["energy_kwh"]) - iqm(u[u.policy == "best_constant"]["energy_kwh"])
    assert summary["ppo"]["improvement_vs_best_constant_kwh"] == pytest.approx(d, rel=1e-12)
    bc = u[u.policy == "best_constant"].set_index("unit_seed")["energy_kwh"]
    orc = u[u.policy == "oracle"].set_index("unit_seed")["energy_kwh"]
    assert np.all(orc.to_numpy() >= bc.reindex(orc.index).to_numpy())


def _parse(argv):
    p = _Parser(prog="bigend")
    add_evaluate_parser(p.add_subparsers())
    return p.parse_args(["evaluate", *argv])


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--out", "x", "--units", "0"], "--units=0 is out of range"),
        (["--out", "x", "--baselines", "best,oracle"], "--baselines"),
        (["--out", "x", "--env-kwargs", "[1]"], "--env-kwargs must be a JSON object"),
        (["--out", "x", "--fidelity", "medium"], "--fidelity"),
    ],
)
def test_cli_argument_errors_exit_2(argv, msg, capsys):
    with pytest.raises(SystemExit) as e:
        _parse(argv)
    assert e.value.code == 2 and msg in capsys.readouterr().err


def test_cli_checks_runs_and_output_before_work(tmp_path, capsys):
    """A run folder without config.yml, or an output path that is a file, exit 2 at once."""
    a = _parse(["--runs", str(tmp_path), "--out", str(tmp_path / "o")])
    assert a.func(a) == 2 and "not a run folder" in capsys.readouterr().err
    f = tmp_path / "file"
    f.write_text("")
    a = _parse(["--out", str(f)])
    assert a.func(a) == 2 and "not a folder" in capsys.readouterr().err
