"""Fixtures of the dataset tests: one 2-worker ``LocalCluster`` per module and a reference
dataset generated once, uninterrupted, that the interrupted runs must reproduce."""

import pytest

#: The env of every dataset test: v0 on the coarse table, episodes cut at 300 steps so
#: that both failed and censored units occur (under the held policy about a third of the
#: units outlive 300 h, env docstring).
ENV_ID = "bigend/BearingWear-v0"
ENV_KWARGS = {"surrogate_grid": "coarse", "max_episode_steps": 300}
SEED = 11
#: Units of the resilience runs: enough that a kill after the first shard lands mid-run.
N_KILL = 48


@pytest.fixture(scope="module")
def client(coarse_env):
    """A ``LocalCluster`` of 2 single-threaded process workers (started after the coarse
    table and numba's cache are built, so the workers only load them)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def reference(client, tmp_path_factory):
    """The uninterrupted dataset of :data:`N_KILL` held-policy units."""
    from agents.datasets import generate_dataset

    out = tmp_path_factory.mktemp("ref") / "ds"
    s = generate_dataset(
        out,
        units=N_KILL,
        seed=SEED,
        env_id=ENV_ID,
        env_kwargs=ENV_KWARGS,
        client=client,
        batch_size=1,
        progress=False,
    )
    assert s["complete"] and s["new"] == N_KILL
    return out
