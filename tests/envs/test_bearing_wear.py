"""``bigend/BearingWear-v1``: the Gymnasium contract, seeding, physics of wear and the
surrogate against the full simulator."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import envs
from envs.bearing_wear import BearingWearEnv
from envs.vector import BearingWearVectorEnv
from simulator.vibration.features import FEATURE_NAMES

COARSE = {"surrogate_grid": "coarse"}


def test_registration_is_idempotent_and_complete():
    """Importing twice and registering again is harmless; the spec has the time limit and
    the vector entry point (Gymnasium registration conventions)."""
    import importlib

    importlib.reload(envs)
    envs.register_envs()
    spec = gym.spec("bigend/BearingWear-v1")
    assert spec.max_episode_steps == 1000
    assert spec.vector_entry_point == "envs.vector:BearingWearVectorEnv"


@pytest.mark.parametrize("fidelity", ["surrogate", "full"])
@pytest.mark.parametrize("obs_mode", ["features", "state", "signal"])
def test_checkers_pass_without_warnings(fidelity, obs_mode):
    """Gymnasium's and SB3's env checkers pass, warnings as errors, every mode."""
    env = gym.make(
        "bigend/BearingWear-v1",
        fidelity=fidelity,
        obs_mode=obs_mode,
        render_mode="rgb_array",
        **COARSE,
    ).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=False)
        sb3_check_env(env, warn=True)
    env.close()
    env.close()  # twice is safe


def _rollout(seed, n, actions, **kw):
    env = BearingWearEnv(**COARSE, **kw)
    obs, info = env.reset(
        seed=seed, options={"roughness_um": 0.3, "viscosity_pas": 0.013, "wear_multiplier": 0.5}
    )
    out = [(obs, 0.0, info)]
    for k in range(n):
        obs, r, term, trunc, info = env.step(actions[k])
        out.append((obs, r, info))
        if term:
            break
    return out


def _same(a, b):
    for (o1, r1, i1), (o2, r2, i2) in zip(a, b, strict=True):
        if not (np.array_equal(o1, o2) and r1 == r2):
            return False
        for k in i1:
            if k != "unit" and not (i1[k] == i2[k] or (i1[k] != i1[k] and i2[k] != i2[k])):
                return False
    return True


def test_same_seed_is_bit_identical_and_seeds_differ():
    """200 steps under a fixed action sequence: identical observations, rewards and infos
    for the same seed; a different seed gives a different trajectory (a reset that
    ignored its seed would fail here)."""
    acts = np.random.default_rng(7).uniform(-1, 1, (200, 2)).astype(np.float32)
    a = _rollout(3, 200, acts)
    b = _rollout(3, 200, acts)
    c = _rollout(4, 200, acts)
    assert len(a) == len(b)
    assert _same(a, b)
    assert not np.array_equal(a[5][0], c[5][0])


def test_full_fidelity_seeding_is_bit_identical():
    """The full simulator path is seeded too (vibration noise, unit draws): 3 steps."""
    acts = np.array([[1, 1], [0, 0], [-1, 1]], dtype=np.float32)
    a = _rollout(11, 3, acts, fidelity="full")
    b = _rollout(11, 3, acts, fidelity="full")
    assert _same(a, b)


@pytest.mark.parametrize(
    ("env_id", "min_resets"),
    # v2's abrasion wears every unit: a random policy's episodes last 154.5 steps at the
    # median (experiments/results/v2/decision_problem.md), so 10,000 steps hold at least
    # ten of them
    [("bigend/BearingWear-v1", 1), ("bigend/BearingWear-v2", 10)],
)
def test_ten_thousand_random_steps_are_finite_and_clearance_grows(env_id, min_resets):
    """10,000 random steps (with resets at failure or the time limit): no NaN or inf in
    observations, rewards or numeric infos; the clearance never decreases within an
    episode (wear only removes material). v1 and v2 (the run-in and abrasion)."""
    env = gym.make(env_id, **COARSE)
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    last_c = info["clearance_um"]
    resets = 0
    for _ in range(10_000):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        for k, v in info.items():
            if isinstance(v, float):
                assert math.isfinite(v) or (k == "rul_h"), (k, v)
        assert info["clearance_um"] >= last_c
        last_c = info["clearance_um"]
        if term or trunc:
            obs, info = env.reset()
            last_c = info["clearance_um"]
            resets += 1
    assert resets >= min_resets


def test_harsh_operation_fails_sooner_than_gentle():
    """Same unit (same seed and options): 3000 rpm / 110 N m fails before 1500 rpm /
    50 N m, because the thinner film raises the Greenwood-Tripp asperity load and the
    sliding speed together (the wear law's physics)."""
    life = {}
    for name, a in (("harsh", [1.0, 1.0]), ("gentle", [-1.0, -1.0])):
        env = gym.make("bigend/BearingWear-v1", **COARSE)
        env.reset(
            seed=5, options={"roughness_um": 0.45, "viscosity_pas": 0.008, "wear_multiplier": 2.0}
        )
        steps = 0
        while True:
            _, _, term, trunc, info = env.step(np.array(a, dtype=np.float32))
            steps += 1
            if term or trunc:
                break
        life[name] = (steps, term, info["clearance_um"])
    assert life["harsh"][1], "harsh operation should fail within the time limit"
    assert life["harsh"][0] < life["gentle"][0] or not life["gentle"][1]


def test_vector_env_matches_single_envs_step_for_step():
    """make_vec(vector_entry_point) sub-env i equals a single surrogate env seeded seed+i,
    bit for bit, up to the first termination (the same kernel and the same draws)."""
    n = 4
    vec = gym.make_vec(
        "bigend/BearingWear-v1", num_envs=n, vectorization_mode="vector_entry_point", **COARSE
    )
    assert isinstance(vec.unwrapped if hasattr(vec, "unwrapped") else vec, BearingWearVectorEnv)
    singles = [BearingWearEnv(**COARSE) for _ in range(n)]
    vo, vi = vec.reset(seed=100)
    so = [s.reset(seed=100 + i)[0] for i, s in enumerate(singles)]
    np.testing.assert_array_equal(vo, np.stack(so))
    rng = np.random.default_rng(1)
    alive = np.ones(n, dtype=bool)
    for _ in range(150):
        acts = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vo, vr, vt, _, vinfo = vec.step(acts)
        for i, s in enumerate(singles):
            if not alive[i]:
                continue
            o, r, t, _, info = s.step(acts[i])
            np.testing.assert_array_equal(vo[i], o)
            assert vr[i] == r and vt[i] == t
            assert vinfo["clearance_um"][i] == info["clearance_um"]
            if t:
                alive[i] = False
    vec.close()


def test_bad_options_and_arguments_raise_clear_errors():
    """Unknown and out-of-range reset options, and bad constructor arguments, name the
    offending value."""
    env = BearingWearEnv(**COARSE)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"clearence_um": 100})
    with pytest.raises(ValueError, match="clearance_um"):
        env.reset(seed=0, options={"clearance_um": 5000})
    with pytest.raises(ValueError, match="obs_mode"):
        BearingWearEnv(obs_mode="pixels")
    with pytest.raises(ValueError, match="wear_acceleration"):
        BearingWearEnv(physics={"wear_acceleration": -1})


def test_info_has_ground_truth_and_reward_terms():
    """info carries the issue's keys; the reward is the sum of its terms; energy is brake
    power times the hours the step ran (3000 rpm, 110 N m: 34.56 kW)."""
    env = BearingWearEnv(**COARSE)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
    for k in (
        "clearance_um",
        "wear_volume_mm3",
        "hmin_um",
        "wear_rate_mm3_h",
        "operating_hours",
        "energy_kwh",
        "event_state",
        "rul_h",
    ):
        assert k in info
    assert r == pytest.approx(info["reward_energy"] + info["reward_failure"])
    power_kw = 110 * 3000 * math.pi / 30 / 1000
    assert info["energy_kwh"] == pytest.approx(power_kw * info["step_hours"], rel=1e-12)
    assert 0.0 <= info["event_state"] <= 1.0


def test_surrogate_agrees_with_full_at_a_table_node():
    """At a node of the table the surrogate and the full simulator are two independent
    pipelines (the table: rtol 1e-5, 2 warm-up cycles, 360-point shell, nominal-roughness
    asperity share; the env's full step: rtol 1e-4, warm start, 180-point shell), both on
    the nominal structure: wear rate within 5 % and every feature within 4 run-to-run
    standard deviations of the table's 4 seeds (plus a 1 % floor for near-deterministic
    features such as speed and load)."""
    opts = {
        "clearance_um": 300.0,
        "viscosity_pas": 0.008,
        "roughness_um": 0.45,
        "wear_multiplier": 1.0,
    }
    # a short step (the rate is compared at about the start clearance) and a service
    # limit inside the table's clearance axis
    ph = {"hours_per_step": 1e-3, "clearance_limit_ratio": 1.5}
    full = BearingWearEnv(fidelity="full", structure="nominal", physics=ph, **COARSE)
    sur = BearingWearEnv(fidelity="surrogate", physics=ph, **COARSE)
    full.reset(seed=1, options=opts)
    sur.reset(seed=1, options=opts)
    a = np.array([1.0, 1.0], dtype=np.float32)  # 3000 rpm, 110 N m: a node
    of, _, _, _, fi = full.step(a)
    os_, _, _, _, si = sur.step(a)
    assert fi["wear_rate_mm3_h"] == pytest.approx(si["wear_rate_mm3_h"], rel=0.05)
    tab = sur.table.query([3000.0], [110.0], [300e-6], [0.008], [0.45e-6])
    mean, std = tab["feat_mean"][0], tab["feat_std"][0]
    tol = 4 * std + 0.01 * np.abs(mean) + 1e-12
    bad = [FEATURE_NAMES[i] for i in np.flatnonzero(np.abs(of - mean) > tol)]
    assert not bad, bad


def test_render_rgb_array():
    """rgb_array frames are uint8 (H, W, 3) images."""
    env = BearingWearEnv(render_mode="rgb_array", **COARSE)
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_discrete_action_wrapper():
    """action_type='discrete' gives Discrete(9) mapped to the 3 x 3 set-point grid."""
    env = BearingWearEnv(action_type="discrete", **COARSE)
    env.reset(seed=0)
    _, _, _, _, info = env.step(8)
    assert (info["speed_rpm"], info["load_nm"]) == (3000.0, 110.0)
    _, _, _, _, info = env.step(0)
    assert (info["speed_rpm"], info["load_nm"]) == (1500.0, 50.0)


@pytest.mark.parametrize("obs_mode", ["features", "state"])
def test_lean_surrogate_step_equals_the_general_step(obs_mode):
    """The single env's lean surrogate step (BearingWearEnv._step_surrogate: one draw of
    all the step's uniforms, the kernel on preallocated arrays, info from one list) is the
    general step's computation: the same observation, reward, flags and every info value,
    of the same Python types, bit for bit (tolerance 0, by definition), over random
    actions through terminations and resets."""
    envs_ = [BearingWearEnv(surrogate_grid="coarse", obs_mode=obs_mode) for _ in range(2)]
    envs_[1]._lean = False  # the general path (the one full fidelity takes)
    acts = np.random.default_rng(3).uniform(-1, 1, (300, 2)).astype(np.float32)
    for e in envs_:
        e.reset(seed=8)
    for a in acts:
        (o0, r0, te0, tr0, i0), (o1, r1, te1, tr1, i1) = (e.step(a) for e in envs_)
        assert np.array_equal(o0, o1) and o0.dtype == o1.dtype
        assert (r0, te0, tr0) == (r1, te1, tr1)
        assert i0.keys() == i1.keys()
        for k in i0:
            assert type(i0[k]) is type(i1[k]), k
            assert i0[k] == i1[k] or (i0[k] != i0[k] and i1[k] != i1[k]), k
        if te0:
            for e in envs_:
                e.reset()
    assert envs_[0]._last.hmin == envs_[1]._last.hmin  # the Response built on demand
