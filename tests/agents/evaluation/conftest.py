"""Fixtures of the evaluation tests: the coarse surrogate of v1 (the protocol's default id,
passed explicitly), a shared runner."""

import pytest

from tests.agents.conftest import COARSE

ENV_V1 = "bigend/BearingWear-v1"
ENV_V0 = "bigend/BearingWear-v0"


@pytest.fixture(scope="module")
def runner(coarse_env):
    from agents.evaluation.runner import UnitRunner

    r = UnitRunner(ENV_V1, COARSE)
    yield r
    r.close()
