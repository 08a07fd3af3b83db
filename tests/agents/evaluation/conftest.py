"""Fixtures of the evaluation tests: the coarse surrogate of v0 (passed explicitly: the
protocol's default id is v1), a shared runner."""

import pytest

from tests.agents.conftest import COARSE

ENV_V0 = "bigend/BearingWear-v0"


@pytest.fixture(scope="module")
def runner(coarse_env):
    from agents.evaluation.runner import UnitRunner

    r = UnitRunner(ENV_V0, COARSE)
    yield r
    r.close()
