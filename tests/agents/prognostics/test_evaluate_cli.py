"""The metrics table and figures of ``evaluate-rul`` and the CLI's argument errors."""

import json

import numpy as np
import pandas as pd
import pytest

from agents.prognostics import evaluate as E
from agents.prognostics.cli import _standalone_parser, main


def _runs():
    # two units, lives 4 h and 2 h, predictions every hour from t = 0
    rows = []
    for unit, life in ((0, 4.0), (1, 2.0)):
        for s in range(int(life) + 1):
            rows.append(
                {"unit": unit, "step": s, "operating_hours": float(s), "rul_realised_h": life - s}
            )
    return pd.DataFrame(rows)


def test_perfect_predictor_scores_the_definitions_ideal():
    truth = _runs()
    pred = truth.rename(columns={"rul_realised_h": "rul_pred_h"})
    last = pred.groupby("unit").nth(1)[["unit", "rul_pred_h"]]  # truncated at step 1
    test_rul = (
        truth.groupby("unit")
        .nth(1)[["unit", "rul_realised_h"]]
        .rename(columns={"rul_realised_h": "rul_h"})
    )
    row, pu = E.score_method("oracle", "surrogate", pred, truth, last, test_rul, max_rul_h=10)
    assert row["rmse_h"] == 0.0 and row["mae_h"] == 0.0 and row["phm08"] == 0.0
    assert row["alpha_lambda"] == 1.0
    # PH = t_EoL - t_first for predictions in the band from the start: mean(4, 2) = 3 h
    assert row["prognostic_horizon_h"] == pytest.approx(3.0)
    assert row["cra"] == pytest.approx(1.0)
    assert row["rmse_ci95"] == [0.0, 0.0]


def test_late_predictor_fails_alpha_lambda_and_costs_phm08():
    truth = _runs()
    pred = truth.assign(rul_pred_h=truth.rul_realised_h + 1.5)  # 1.5 h late everywhere
    last = pred.groupby("unit").nth(1)[["unit", "rul_pred_h"]]
    test_rul = (
        truth.groupby("unit")
        .nth(1)[["unit", "rul_realised_h"]]
        .rename(columns={"rul_realised_h": "rul_h"})
    )
    row, _ = E.score_method("late", "surrogate", pred, truth, last, test_rul, max_rul_h=10)
    assert row["rmse_h"] == pytest.approx(1.5)
    assert row["phm08"] == pytest.approx(2 * np.expm1(0.15))  # a sum over the 2 units
    # at lambda 0.5 the true RUL is 2 h (unit 0) and 1 h (unit 1): 1.5 h off is outside
    # +-20 % for both
    assert row["alpha_lambda"] == 0.0
    # band r* +- 0.2 t_EoL is +-0.8 h and +-0.4 h: never inside -> PH 0
    assert row["prognostic_horizon_h"] == 0.0


def test_write_table_and_figures(tmp_path, unit_frames):
    frame, cols, train, test = unit_frames
    from agents.prognostics.health_index import fit_health_index

    hi = fit_health_index(frame, cols, train)
    full = frame[frame.unit.isin(test)]
    trunc = full[full.step <= full.groupby("unit").step.transform("max") // 2]
    pl = hi.predict(trunc, last_only=True)
    tr = trunc.sort_values("step").groupby("unit").tail(1)
    test_rul = tr[["unit", "rul_realised_h"]].rename(columns={"rul_realised_h": "rul_h"})
    pf = hi.predict(full)
    row, _ = E.score_method(
        "health_index", "surrogate", pf, full, pl, test_rul, max_rul_h=hi.config.max_rul_h
    )
    paths = E.write_table([row], tmp_path)
    data = json.loads(paths["json"].read_text())
    assert data[0]["method"] == "health_index" and len(data[0]["rmse_ci95"]) == 2
    lo, hi_ = data[0]["rmse_ci95"]
    assert lo <= data[0]["rmse_h"] <= hi_
    assert "rmse_ci95_lo" in pd.read_csv(paths["csv"]).columns
    assert paths["md"].read_text().count("\n") == 3
    fq = E.feature_quality(frame, cols, train)
    assert fq[["monotonicity", "prognosability", "trendability"]].stack().between(0, 1).all()
    E.plot_feature_quality(fq, tmp_path / "fq.png")
    E.plot_rul_profiles({"hi": pf}, full, tmp_path / "p.png", units=test[:2])
    E.plot_error_vs_life({"hi": pf}, full, tmp_path / "e.png")
    for f in ("fq.png", "p.png", "e.png"):
        assert (tmp_path / f).stat().st_size > 1000


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["fit-rul", "--data", "d", "--model", "cnn", "--out", "o"], "--model"),
        (
            ["fit-rul", "--data", "d", "--model", "mlp", "--out", "o", "--window", "0"],
            "--window=0 is out of range",
        ),
        (
            ["evaluate-rul", "--data", "d", "--runs", "r", "--out", "o", "--alpha", "2"],
            "--alpha=2 is out of range",
        ),
    ],
)
def test_parser_errors_exit_2_naming_the_argument(argv, needle, capsys):
    with pytest.raises(SystemExit) as exc:
        _standalone_parser().parse_args(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_progpy_flag_and_missing_paths_are_clear_errors(tmp_path, capsys, monkeypatch):
    """``--progpy`` without ProgPy installed (hidden here) names the flag and the extra."""
    import sys

    monkeypatch.setitem(sys.modules, "progpy", None)
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text("{}")
    assert (
        main(
            [
                "evaluate-rul",
                "--data",
                str(tmp_path),
                "--runs",
                str(run),
                "--progpy",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "--progpy" in err and "bigend-gym[progpy]" in err
    assert (
        main(
            [
                "evaluate-rul",
                "--data",
                str(tmp_path),
                "--runs",
                str(tmp_path / "nope"),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "--runs" in capsys.readouterr().err
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["fit-rul", "--data", str(tmp_path), "--model", "mlp", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err
