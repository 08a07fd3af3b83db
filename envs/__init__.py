"""Gymnasium environments of big-end bearing wear (ids under ``bigend/``).

Importing this package registers ``bigend/BearingWear-v1``, ``bigend/BearingWear-v2``
(v1 with ``EnvPhysics(wear_growth="run-in")``: the worn profile's running-in and
three-body abrasion) and the previous ``bigend/BearingWear-v0`` (idempotently).
"""

import warnings
from collections.abc import Mapping

from gymnasium.envs.registration import register, registry

from .backend import EnvPhysics, UnitParams
from .bearing_wear import BearingWearEnv

__all__ = [
    "BearingWearEnv",
    "EnvPhysics",
    "UnitParams",
    "ENV_ID",
    "ENV_ID_V2",
    "ENV_ID_V0",
    "register_envs",
    "v2_physics",
]

ENV_ID = "bigend/BearingWear-v1"
#: v1's process with the worn profile carried (``wear_growth="run-in"``).
ENV_ID_V2 = "bigend/BearingWear-v2"
#: The previous version, kept unchanged (:mod:`envs.v0`).
ENV_ID_V0 = "bigend/BearingWear-v0"


def v2_physics(physics=None):
    """The physics of ``bigend/BearingWear-v2``: ``physics`` (None, a mapping or an
    :class:`EnvPhysics`) with ``wear_growth="run-in"`` unless it names ``wear_growth``
    itself (an :class:`EnvPhysics` is taken as it is)."""
    if physics is None:
        return EnvPhysics(wear_growth="run-in")
    if isinstance(physics, Mapping):
        return {"wear_growth": "run-in", **physics}
    return physics


def _make_v2(physics=None, **kwargs):
    """Entry point of ``bigend/BearingWear-v2`` (:func:`v2_physics`)."""
    return BearingWearEnv(physics=v2_physics(physics), **kwargs)


def _make_v2_vector(num_envs, physics=None, **kwargs):
    """Vector entry point of ``bigend/BearingWear-v2`` (:func:`v2_physics`)."""
    from .vector import BearingWearVectorEnv

    return BearingWearVectorEnv(num_envs, physics=v2_physics(physics), **kwargs)


def register_envs() -> None:
    """Register the environments unless already registered."""
    if ENV_ID not in registry:
        register(
            id=ENV_ID,
            entry_point="envs.bearing_wear:BearingWearEnv",
            vector_entry_point="envs.vector:BearingWearVectorEnv",
            max_episode_steps=1000,
        )
    if ENV_ID_V2 not in registry:
        register(
            id=ENV_ID_V2,
            entry_point="envs:_make_v2",
            vector_entry_point="envs:_make_v2_vector",
            max_episode_steps=1000,
        )
    if ENV_ID_V0 not in registry:
        register(
            id=ENV_ID_V0,
            entry_point="envs.v0.bearing_wear:BearingWearEnv",
            vector_entry_point="envs.v0.vector:BearingWearVectorEnv",
            max_episode_steps=1000,
        )


register_envs()
# Gymnasium calls every id below the highest version "out of date". v1 is not: it is the
# uniform-growth process every committed result was made on, kept beside v2's run-in
# (the Version History of envs.bearing_wear), so its notice is not shown.
warnings.filterwarnings(
    "ignore", message=r".*bigend/BearingWear-v1 is out of date.*", category=DeprecationWarning
)
