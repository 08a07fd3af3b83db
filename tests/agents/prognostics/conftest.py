"""Run-to-failure units of the real environment for the prognostics tests.

24 units of ``bigend/BearingWear-v0`` on the coarse surrogate table, each held at its own
random set-point (speed and load actions drawn in [0.2, 1] x [0.2, 0.8], the upper part of
the ranges, so that lives span tens of 0.25-h steps), run until failure; units that reach
the 300-step limit without failing are skipped (their RUL is censored), drawing more. The
ground truth comes from ``info``; ``rul_realised_h`` is the hours left to the unit's failure
step. The observation's 28 features are the feature columns (named from
``simulator.vibration.features.FEATURE_NAMES``, the only import of it in these tests).
"""

import numpy as np
import pandas as pd
import pytest

from tests.agents.conftest import COARSE

N_UNITS = 24
HOURS_PER_STEP = 0.25
MAX_STEPS = 300


def rollout_units(env_id, n_units, seed, env_kwargs):
    """Per-step DataFrame of ``n_units`` run-to-failure units (see the module docstring)."""
    import gymnasium as gym

    import envs  # noqa: F401
    from simulator.vibration.features import FEATURE_NAMES

    env = gym.make(env_id, max_episode_steps=MAX_STEPS, **env_kwargs)
    rng = np.random.default_rng(seed)
    rows = []
    unit = 0
    while unit < n_units:
        action = np.array([rng.uniform(0.2, 1.0), rng.uniform(0.2, 0.8)], dtype=np.float32)
        obs, info = env.reset(seed=int(rng.integers(2**31)))
        recs = []
        step = 0
        while True:
            recs.append((step, obs.astype(np.float64), dict(info)))
            if info.get("failure"):
                break
            obs, _, term, trunc, info = env.step(action)
            step += 1
            if trunc and not term:
                break
        if not recs[-1][2].get("failure"):
            continue  # censored: never failed within the limit
        t_fail = recs[-1][2]["operating_hours"]
        for s, o, inf in recs:
            row = {"unit": unit, "step": s}
            row.update({k: float(v) for k, v in zip(FEATURE_NAMES, o, strict=True)})
            row["operating_hours"] = inf["operating_hours"]
            row["clearance_um"] = inf["clearance_um"]
            row["wear_volume_mm3"] = inf["wear_volume_mm3"]
            row["rul_h"] = inf["rul_h"]
            row["rul_realised_h"] = t_fail - inf["operating_hours"]
            rows.append(row)
        unit += 1
    env.close()
    return pd.DataFrame(rows), list(FEATURE_NAMES)


@pytest.fixture(scope="session")
def unit_frames(coarse_env):
    """(frame, feature_columns, train_units, test_units) of 24 units (16 train, 8 test)."""
    frame, cols = rollout_units(
        "bigend/BearingWear-v0",
        N_UNITS,
        seed=2024,
        env_kwargs={**COARSE, "physics": {"hours_per_step": HOURS_PER_STEP}},
    )
    units = np.arange(N_UNITS)
    return frame, cols, list(units[:16]), list(units[16:])
