"""Run-to-failure datasets on Dask: reproducibility whatever the workers, resilience to a
lost worker and a killed driver, detection of damaged shards, the schema, and the RUL
labels' definitions (issue 13)."""

import filecmp
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from agents.datasets import DatasetRequestError, generate_dataset, load_dataset
from agents.datasets import layout as L

from .conftest import ENV_ID, ENV_ID_V0, ENV_KWARGS, MAX_STEPS, N_KILL, SEED, V1_FAILURES

REPO = Path(__file__).resolve().parents[3]


def _files(root):
    root = Path(root)
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob("*")
        if p.is_file() and not p.name.startswith(".tmp-")
    )


def _assert_same_files(a, b):
    fa, fb = _files(a), _files(b)
    assert fa == fb
    bad = [f for f in fa if not filecmp.cmp(Path(a) / f, Path(b) / f, shallow=False)]
    assert bad == []


#: Ground-truth columns the v1 env provides and v0 does not (env docstrings, ``info``).
V1_ONLY = (
    "step_hours",
    "wear_depth_um",
    "scar_depth_um",
    "layer",
    "wear_factor",
    "contamination",
    "oil_age_h",
    "failure_mode_next",
)


def _shards_present(root):
    d = Path(root) / L.UNITS_DIR
    return len(list(d.glob("unit-*.json"))) if d.is_dir() else 0


def test_one_and_two_workers_give_the_same_dataset(client, reference, tmp_path):
    """Reproducibility whatever the worker count: every unit draws only from its own
    SeedSequence-derived seeds, so 8 units made by a 1-worker cluster and by the shared
    2-worker cluster are identical value for value (Parquet read back) and byte for byte.
    A unit's shard does not depend on how many units the dataset has either, so the
    8-unit shards equal the first 8 of the 48-unit reference."""
    one, two = tmp_path / "one", tmp_path / "two"
    kw = dict(units=8, seed=SEED, env_id=ENV_ID, env_kwargs=ENV_KWARGS, progress=False)
    s1 = generate_dataset(one, workers=1, **kw)
    s2 = generate_dataset(two, client=client, **kw)
    assert s1["complete"] and s2["complete"] and s1["new"] == s2["new"] == 8
    for u in range(8):
        t1 = pq.read_table(L.shard_path(one, u))
        t2 = pq.read_table(L.shard_path(two, u))
        assert t1.equals(t2)
        assert filecmp.cmp(L.shard_path(one, u), L.shard_path(reference, u), shallow=False)
    _assert_same_files(one, two)
    # the units differ from one another (the per-unit seeds do something)
    d = load_dataset(two)
    first = d.frame[d.frame["step"] == 0].set_index("unit")
    assert first["clearance_um"].nunique() == 8


def test_schema_in_meta_matches_the_files(reference):
    """meta.json's schema is the files' schema: the same columns in the same order with
    the same Arrow types in every shard, each with a unit and a meaning, and the card
    lists every column; the required columns of the issue are present under their names."""
    meta = json.loads((Path(reference) / L.META_FILE).read_text())
    sch = meta["schema"]
    names = [c["column"] for c in sch]
    types = {
        "int32": "int32",
        "float64": "double",
        "float32": "float",
        "string": "string",
        "bool": "bool",
    }
    for u in range(N_KILL):
        s = pq.read_schema(L.shard_path(reference, u))
        assert s.names == names
        assert [str(s.field(n).type) for n in names] == [types[c["dtype"]] for c in sch]
    for col in (
        "unit",
        "step",
        "operating_hours",
        "speed_rpm",
        "load_nm",
        "clearance_um",
        "event_state",
        "rul_h",
        "rul_realised_h",
        "failure",
        "censored",
    ):
        assert col in names
    assert all(c["unit"] and c["meaning"] for c in sch)
    card = (Path(reference) / L.CARD_FILE).read_text()
    assert all(f"| `{n}` |" in card for n in names)
    # the v1 env's ground truth is kept, with its string columns as strings
    for col in V1_ONLY:
        assert col in names
    dtypes = {c["column"]: c["dtype"] for c in sch}
    assert dtypes["layer"] == dtypes["failure_mode_next"] == "string"
    d = load_dataset(reference)
    assert d.feature_columns == meta["feature_columns"] and len(d.feature_columns) == 28
    assert d.feature_columns[-2:] == ["obs_speed_rpm", "obs_load_nm"]
    assert meta["counts"]["units"] == N_KILL
    assert meta["counts"]["rows"] == len(d.frame)
    assert meta["counts"]["failures"] + meta["counts"]["censored"] == N_KILL


def test_realised_rul_counts_down_to_zero_at_failure(reference):
    """Definition of ``rul_realised_h``: the unit's last operating hours minus the row's,
    so it is exactly 0 on the last row and falls by the row's ``step_hours`` per step:
    ``hours_per_step`` (25 h, EnvPhysics default) on every step but a failing one, which
    ends at the crossing time (0 < step <= 25 h; env docstring, "Episode End").
    ``failure`` is one of the v1 env's four events on a failed unit's last row only and
    the empty string elsewhere; censored units ran into the 40-step limit; the event
    state never rises and is exactly 0 at failure (envs.degradation's health index)."""
    d = load_dataset(reference)
    assert d.meta["counts"]["failures"] > 0 and d.meta["counts"]["censored"] > 0
    for _, g in d.frame.groupby("unit"):
        r = g["rul_realised_h"].to_numpy()
        h = g["operating_hours"].to_numpy()
        dt = g["step_hours"].to_numpy()
        assert r[-1] == 0.0
        np.testing.assert_array_equal(r, h[-1] - h)
        # hours are sums of the step lengths: float64 rounding of ~1000 h, << 1e-9 h
        np.testing.assert_allclose(np.diff(r), -dt[1:], rtol=0, atol=1e-9)
        assert dt[0] == 0.0 and (dt[1:-1] == 25.0).all() and 0.0 < dt[-1] <= 25.0
        assert (g["step"].to_numpy() == np.arange(len(g))).all()
        assert (np.diff(g["event_state"].to_numpy()) <= 0.0).all()
        f = g["failure"].tolist()
        cens = bool(g["censored"].iloc[0])
        assert g["censored"].nunique() == 1
        assert all(x == "" for x in f[:-1])
        if cens:
            assert len(g) == MAX_STEPS + 1 and f[-1] == "" and dt[-1] == 25.0
            assert g["event_state"].iloc[-1] > 0.0
        else:
            assert f[-1] in V1_FAILURES
            assert g["event_state"].iloc[-1] == 0.0


def test_v1_ground_truth_columns_follow_the_event_definitions(reference):
    """The v1 columns carry the env's definitions (env docstring, ``envs.degradation``):
    ``wear_depth_um`` is the clearance rise since the unit was new (row 0, before any
    wear); a ``clearance_limit`` failure ends at 2.5 x the initial clearance; a
    ``lining_wear_through`` one ends with the scar 250 um deep (the 0.25 mm AlSn20Cu
    lining of the default bimetal shell), where ``layer`` turns from ``lining`` to
    ``steel``; before that the scar is in the lining. Under a held set-point the events
    are crossed in clearance order, so from row 1 (the first held step) the mode the unit
    heads for (``failure_mode_next``) is the one it fails by. The failing step ends at the
    crossing, solved to 1e-12 relative (envs.degradation), hence rtol 1e-9."""
    d = load_dataset(reference)
    seen = set()
    for _, g in d.frame.groupby("unit"):
        c = g["clearance_um"].to_numpy()
        # the same difference in [um]: float64 rounding of ~100 um values
        np.testing.assert_allclose(g["wear_depth_um"].to_numpy(), c - c[0], rtol=0, atol=1e-9)
        last = g.iloc[-1]
        layers = g["layer"].tolist()
        mode = last["failure"]
        seen.add(mode)
        if mode == "clearance_limit":
            assert last["clearance_um"] == pytest.approx(2.5 * c[0], rel=1e-9)
        if mode == "lining_wear_through":
            assert last["scar_depth_um"] == pytest.approx(250.0, rel=1e-9)
            assert layers[-1] == "steel"
        else:
            assert layers[-1] == "lining"
        assert all(x == "lining" for x in layers[:-1])
        assert (g["scar_depth_um"].iloc[:-1] < 250.0).all()
        if mode:
            assert set(g["failure_mode_next"].iloc[1:]) == {mode}
    # seed 11's dataset holds both modes of the bimetal shell's drawn units
    assert {"clearance_limit", "lining_wear_through"} <= seen


def test_test_rul_is_the_time_from_truncation_to_failure(reference):
    """C-MAPSS convention: each test unit is cut at a step inside its life and
    ``test_rul.csv`` holds the true RUL there, which must equal the hours between that
    step and the unit's last row read from the full shard; the splits partition the
    units; ``split("test")`` ends each unit at its truncation step."""
    d = load_dataset(reference)
    allu = sorted(d.splits["train"] + d.splits["validation"] + d.splits["test"])
    assert allu == list(range(N_KILL))
    assert sorted(d.test_rul["unit"]) == d.splits["test"]
    full = d.frame.set_index(["unit", "step"])["operating_hours"]
    for _, row in d.test_rul.iterrows():
        u, k = int(row["unit"]), int(row["truncation_step"])
        last = int(d.frame.loc[d.frame["unit"] == u, "step"].max())
        assert 0 <= k < last
        assert row["rul_h"] == full[(u, last)] - full[(u, k)]
        assert row["operating_hours"] == full[(u, k)]
    cut = d.split("test")
    for _, row in d.test_rul.iterrows():
        assert (cut["unit"] == row["unit"]).sum() == row["truncation_step"] + 1
    assert len(d.split("test", truncated=False)) > len(cut)
    with pytest.raises(ValueError, match="name='dev'"):
        d.split("dev")


def test_shard_rows_are_the_env_trajectory(reference):
    """A shard is the env's own trajectory: rebuilding unit 3 by hand from the documented
    seeds (reset seed = 63 bits of SeedSequence(seed, spawn_key=(0, u)), held set-point =
    two uniforms of default_rng(SeedSequence(seed, spawn_key=(1, u)))) gives row 0 the
    reset observation and row k the observation after step k, bit for bit."""
    import gymnasium as gym

    from agents.policies import make_policy

    u = 3
    s = int(np.random.SeedSequence(SEED, spawn_key=(0, u)).generate_state(1, np.uint64)[0] >> 1)
    rng = np.random.default_rng(np.random.SeedSequence(SEED, spawn_key=(1, u)))
    env = gym.make(ENV_ID, **ENV_KWARGS)
    speed, load = rng.uniform(1500.0, 3000.0), rng.uniform(50.0, 110.0)
    pol = make_policy("constant", env, speed_rpm=speed, load_nm=load)
    obs, info = env.reset(seed=s)
    obs_rows, clr = [obs], [info["clearance_um"]]
    while True:
        obs, _, te, tr, info = env.step(pol(obs, info))
        obs_rows.append(obs)
        clr.append(info["clearance_um"])
        if te or tr:
            break
    g = load_dataset(reference).frame.query("unit == @u")
    feats = g[L.feature_column_names()].to_numpy()
    np.testing.assert_array_equal(feats, np.stack(obs_rows))
    np.testing.assert_array_equal(g["clearance_um"].to_numpy(), np.array(clr))
    assert g["speed_rpm"].iloc[1] == pytest.approx(speed, abs=1e-3)  # float32 action
    meta = json.loads((Path(reference) / L.META_FILE).read_text())
    assert meta["units"][u]["seed"] == s


def test_killed_worker_is_replaced_and_every_unit_written_once(client, reference, tmp_path):
    """Worker loss: one worker process is SIGKILLed as soon as the first shard appears
    (the run takes several seconds more); the nanny replaces it, the scheduler
    reschedules its task, and the dataset still has every unit exactly once, with the
    same bytes as the uninterrupted reference."""
    out = tmp_path / "ds"
    pids = list(client.run(os.getpid).values())
    assert len(pids) == 2
    res = {}

    def run():
        res["s"] = generate_dataset(
            out,
            units=N_KILL,
            seed=SEED,
            env_id=ENV_ID,
            env_kwargs=ENV_KWARGS,
            client=client,
            batch_size=1,
            progress=False,
        )

    th = threading.Thread(target=run)
    th.start()
    t0 = time.monotonic()
    while _shards_present(out) == 0 and time.monotonic() - t0 < 60:
        time.sleep(0.005)
    os.kill(pids[0], signal.SIGKILL)
    at_kill = _shards_present(out)
    th.join(120)
    assert not th.is_alive()
    assert 0 < at_kill < N_KILL  # the kill landed mid-run
    assert res["s"]["complete"] and res["s"]["new"] == N_KILL
    d = load_dataset(out)
    assert sorted(d.frame["unit"].unique()) == list(range(N_KILL))
    assert not d.frame.duplicated(["unit", "step"]).any()
    _assert_same_files(out, reference)
    client.wait_for_workers(2, timeout=60)
    assert pids[0] not in client.run(os.getpid).values()


#: Run in a child process before the figures are drawn: another style, font, dpi,
#: locale formatting and line width, all of which the figures must not pick up.
_POLLUTE = (
    "import matplotlib.pyplot as plt; plt.style.use('ggplot'); "
    "plt.rcParams.update({'font.family': 'serif', 'figure.dpi': 72.0, 'savefig.dpi': 300.0, "
    "'axes.formatter.use_locale': True, 'lines.linewidth': 3.0}); "
)


def test_figures_are_the_same_bytes_in_fresh_processes(reference, tmp_path):
    """Byte-determinism of the figures (the files a resumed run must reproduce): the
    reference's PNGs, drawn in this test process after the other tests, are redrawn from
    the same dataset in two fresh processes, one with another hash seed, one with other
    rcParams and style set first and an empty matplotlib config folder (so it rebuilds
    its font cache); all three are the same bytes, and they carry no time or software
    tag (PNG tIME / tEXt Software chunks)."""
    env0 = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    runs = (
        ("", {"PYTHONHASHSEED": "1"}),
        (_POLLUTE, {"PYTHONHASHSEED": "2", "MPLCONFIGDIR": str(tmp_path / "mplconfig")}),
    )
    dirs = []
    for k, (pre, extra) in enumerate(runs):
        d = tmp_path / f"redraw{k}"
        shutil.copytree(reference, d)
        shutil.rmtree(d / L.FIGURES_DIR)
        code = f"import sys; {pre}from agents.datasets.figures import render_figures; "
        code += "render_figures(sys.argv[1])"
        r = subprocess.run(
            [sys.executable, "-c", code, str(d)],
            cwd=REPO,
            env={**env0, **extra},
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr[-2000:]
        dirs.append(d)
    for name in ("paths.png", "lives.png"):
        ref = (Path(reference) / L.FIGURES_DIR / name).read_bytes()
        assert ref[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"tIME" not in ref and b"Software" not in ref
        for d in dirs:
            assert (d / L.FIGURES_DIR / name).read_bytes() == ref, (name, d)


def _cli(out, extra=()):
    return [
        sys.executable,
        "-m",
        "agents.datasets",
        "--units",
        str(N_KILL),
        "--out",
        str(out),
        "--seed",
        str(SEED),
        "--env-id",
        ENV_ID,
        "--surrogate-grid",
        "coarse",
        "--max-steps",
        str(MAX_STEPS),
        "--workers",
        "2",
        "--batch-size",
        "1",
        "--no-progress",
        *extra,
    ]


# in the fast set: two CLI runs (driver, cluster, workers each), 11 s of test call on a
# quiet 2-core host (19-23 s with the session's set-up; 12-28 s at load 5-6, 25-32 s at
# load 8-12; 13 of 13 passed); the figures' bytes, which once differed here, are
# deterministic by construction (test_figures_are_the_same_bytes_in_fresh_processes)
def test_killed_driver_then_rerun_gives_the_same_files(reference, tmp_path):
    """Nothing lost: the CLI (driver and its local workers, one process group) is
    SIGKILLed after the first shards appear; rerunning the same command resumes (the
    finished units are not redone) and leaves exactly the files of one uninterrupted run."""
    out = tmp_path / "ds"
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    p = subprocess.Popen(
        _cli(out),
        cwd=REPO,
        env=env,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    t0 = time.monotonic()
    while _shards_present(out) < 2 and time.monotonic() - t0 < 240 and p.poll() is None:
        time.sleep(0.005)
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    at_kill = _shards_present(out)
    assert 0 < at_kill < N_KILL
    assert not (out / L.META_FILE).exists()
    r = subprocess.run(_cli(out), cwd=REPO, env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r"\((\d+) new, (\d+) resumed\)", r.stdout)
    assert m, r.stdout
    new, resumed = int(m.group(1)), int(m.group(2))
    # a shard finished between the count and the kill is resumed too
    assert new + resumed == N_KILL and resumed >= at_kill
    _assert_same_files(out, reference)


def test_corrupt_or_partial_shards_are_detected_and_redone(client, reference, tmp_path):
    """A shard cut short (a crash mid-copy), one with flipped bytes of the same length,
    and one whose sidecar is missing (a crash between the shard and its sidecar) fail the
    checksum / read-back check and are redone; the others are kept; the result equals the
    reference byte for byte."""
    out = tmp_path / "ds"
    shutil.copytree(reference, out)
    p0 = Path(L.shard_path(out, 0))
    p0.write_bytes(p0.read_bytes()[: p0.stat().st_size // 2])
    p1 = Path(L.shard_path(out, 1))
    b = bytearray(p1.read_bytes())
    b[len(b) // 2] ^= 0xFF
    p1.write_bytes(bytes(b))
    Path(L.sidecar_path(out, 2)).unlink()
    (out / L.META_FILE).unlink()
    (out / "units" / ".tmp-junk.parquet").write_bytes(b"x")
    sch = json.loads((Path(reference) / L.META_FILE).read_text())["schema"]
    assert [L.verify_shard(out, u, sch) is None for u in range(4)] == [True, True, True, False]
    s = generate_dataset(
        out,
        units=N_KILL,
        seed=SEED,
        env_id=ENV_ID,
        env_kwargs=ENV_KWARGS,
        client=client,
        progress=False,
    )
    assert s["new"] == 3 and s["resumed"] == N_KILL - 3
    _assert_same_files(out, reference)


def test_a_different_request_is_refused(reference, tmp_path):
    """A changed command line into an existing dataset folder is refused, naming what
    differs, and nothing is written; so is a non-empty folder that is no dataset."""
    before = {f: (Path(reference) / f).stat().st_mtime_ns for f in _files(reference)}
    with pytest.raises(DatasetRequestError, match=r"seed: 11 there, 12 now"):
        generate_dataset(
            reference, units=N_KILL, seed=12, env_id=ENV_ID, env_kwargs=ENV_KWARGS, progress=False
        )
    with pytest.raises(DatasetRequestError, match=r"policy"):
        generate_dataset(
            reference,
            units=N_KILL,
            seed=SEED,
            policy="duty",
            env_id=ENV_ID,
            env_kwargs=ENV_KWARGS,
            progress=False,
        )
    assert {f: (Path(reference) / f).stat().st_mtime_ns for f in _files(reference)} == before
    (tmp_path / "x.txt").write_text("mine")
    with pytest.raises(DatasetRequestError, match="not a dataset folder"):
        generate_dataset(tmp_path, units=2, env_id=ENV_ID, env_kwargs=ENV_KWARGS, progress=False)
    with pytest.raises(ValueError, match=r"units=0.*\[1, 1000000\]"):
        generate_dataset(tmp_path / "n", units=0, env_id=ENV_ID, progress=False)
    with pytest.raises(ValueError, match=r"policy='gentle' is not allowed"):
        generate_dataset(tmp_path / "n", units=2, policy="gentle", env_id=ENV_ID, progress=False)
    with pytest.raises(ValueError, match=r"env_id='bigend/Nope-v0' is not registered"):
        generate_dataset(tmp_path / "n", units=2, env_id="bigend/Nope-v0", progress=False)


def test_duty_policy_and_signals(client, tmp_path):
    """``--policy duty --signals``: the commanded set-points are those of the daily
    schedule (read back from the shard), and ``signals.h5`` holds one float32 dataset
    per unit with one raw window per shard row (chunked by row, compressed), plus an index
    of (unit, first row, rows) consistent with the shards."""
    import h5py

    from agents.policies import DEFAULT_DUTY_SCHEDULE

    out = tmp_path / "ds"
    kw = {"surrogate_grid": "coarse", "max_episode_steps": 6}
    s = generate_dataset(
        out,
        units=3,
        seed=5,
        policy="duty",
        env_id=ENV_ID,
        env_kwargs=kw,
        signals=True,
        client=client,
        progress=False,
    )
    assert s["complete"]
    d = load_dataset(out)
    sched = {(sp, ld) for _, sp, ld in DEFAULT_DUTY_SCHEDULE}
    for _, g in d.frame.groupby("unit"):
        for sp, ld in zip(g["speed_rpm"].iloc[1:], g["load_nm"].iloc[1:], strict=True):
            assert min(abs(sp - a) + abs(ld - b) for a, b in sched) < 2e-3
    with h5py.File(out / L.SIGNALS_FILE, "r") as f:
        idx = f["index"][()]
        first = 0
        for u in range(3):
            x = f["units"][f"unit-{u:05d}"]
            rows = int((d.frame["unit"] == u).sum())
            assert x.shape == (rows, 16384) and x.dtype == np.float32
            assert x.chunks == (1, 16384) and x.compression == "gzip"
            assert tuple(idx[u]) == (u, first, rows)
            first += rows
            assert np.isfinite(x[()]).all() and float(np.abs(x[0]).max()) > 0
    assert not (out / "signals").exists() or not any((out / "signals").iterdir())


def test_cli_argument_errors_exit_2_with_one_line(tmp_path, capsys):
    """Bad arguments: exit 2 and one line naming the argument and the allowed range."""
    from agents.datasets.__main__ import main

    for argv, pat in (
        (["--units", "0", "--out", str(tmp_path)], "--units=0 is out of range"),
        (["--units", "2", "--out", str(tmp_path), "--workers", "0"], "--workers=0"),
        (
            ["--units", "2", "--out", str(tmp_path), "--policy", "agent:/nonexistent"],
            "not a trained agent's folder",
        ),
        (["--units", "2", "--out", str(tmp_path), "--policy", "bold"], "choose one of"),
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert pat in err and len(err.strip().splitlines()) == 1, err


def test_env_kwargs_cannot_smuggle_fidelity(tmp_path):
    """fidelity and record_signal are arguments of their own (they are part of the
    request): passing them in env_kwargs is an error naming the key."""
    with pytest.raises(ValueError, match="'fidelity'"):
        generate_dataset(tmp_path, units=1, env_id=ENV_ID, env_kwargs={"fidelity": "full"})


def test_v0_datasets_remain_supported(client, tmp_path):
    """The kept v0 env still makes datasets: its 1-h steps give ``rul_realised_h`` steps of
    exactly -1 h (v0 EnvPhysics default), its ``""`` before failure stays ``""``, and the
    v1-only ground truth is absent from the schema, not filled with junk."""
    out = tmp_path / "v0"
    s = generate_dataset(
        out,
        units=3,
        seed=SEED,
        env_id=ENV_ID_V0,
        env_kwargs={"surrogate_grid": "coarse", "max_episode_steps": 30},
        client=client,
        progress=False,
    )
    assert s["complete"] and s["new"] == 3
    d = load_dataset(out)
    names = [c["column"] for c in d.meta["schema"]]
    assert not any(col in names for col in V1_ONLY)
    assert {"clearance_um", "event_state", "rul_h", "rul_realised_h", "failure"} <= set(names)
    for _, g in d.frame.groupby("unit"):
        r = g["rul_realised_h"].to_numpy()
        np.testing.assert_allclose(np.diff(r), -1.0, rtol=0, atol=1e-9)
        assert r[-1] == 0.0
        cens = bool(g["censored"].iloc[0])
        assert all(x == "" for x in g["failure"].iloc[:-1])
        assert (g["failure"].iloc[-1] == "") == cens
        if cens:
            assert len(g) == 31


def test_request_code_digest_covers_envs_and_agents(monkeypatch, tmp_path):
    """A resumed dataset must never mix shards of different code: the request's digest
    changes when the sources of ``envs`` (kernels, shipped tables) or ``agents``
    (policies, generator) change, not only those of ``simulator``."""
    import os

    import envs
    import simulator.io as sio
    from agents.datasets import generate as g

    base = g._dataset_code_digest()
    real = sio.tree_digest
    envs_root = os.path.dirname(os.path.abspath(envs.__file__))

    def edited(root, exts=(".py", ".npz")):
        return "edited" if os.path.abspath(root) == envs_root else real(root, exts)

    monkeypatch.setattr(sio, "tree_digest", edited)
    assert g._dataset_code_digest() != base
    # tree_digest itself: a one-byte edit changes it, __pycache__ does not
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "__pycache__").mkdir()
    d0 = real(tmp_path)
    (tmp_path / "__pycache__" / "a.pyc").write_bytes(b"\0")
    assert real(tmp_path) == d0
    (tmp_path / "a.py").write_text("x = 2\n")
    assert real(tmp_path) != d0


def test_v2_datasets_carry_the_run_in(client, tmp_path):
    """``--env-id bigend/BearingWear-v2`` makes datasets of the run-in process: the
    request records the id, the env it rebuilds (what the ProgPy baseline models,
    :func:`agents.prognostics.progpy_baseline.physics_of_dataset`) runs
    ``wear_growth="run-in"``, its units end in v1's events, and the wear columns count up
    (wear only removes material)."""
    from agents.prognostics.progpy_baseline import physics_of_dataset

    out = tmp_path / "v2"
    s = generate_dataset(
        out, units=3, seed=SEED, env_id="bigend/BearingWear-v2",
        env_kwargs={"surrogate_grid": "coarse", "max_episode_steps": 400}, client=client,
        progress=False,
    )  # fmt: skip
    assert s["complete"] and s["new"] == 3
    d = load_dataset(out)
    assert d.meta["env_id"] == "bigend/BearingWear-v2"
    _, physics = physics_of_dataset(d.meta)
    assert physics.wear_growth == "run-in"
    for _, g in d.frame.groupby("unit"):
        assert np.all(np.diff(g["clearance_um"].to_numpy()) >= 0)
        last = g["failure"].iloc[-1]
        assert last in V1_FAILURES or (last == "" and bool(g["censored"].iloc[0]))
