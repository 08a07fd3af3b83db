"""Gymnasium environments of big-end bearing wear (ids under ``bigend/``).

Importing this package registers ``bigend/BearingWear-v1`` and the previous
``bigend/BearingWear-v0`` (idempotently).
"""

from gymnasium.envs.registration import register, registry

from .backend import EnvPhysics, UnitParams
from .bearing_wear import BearingWearEnv

__all__ = ["BearingWearEnv", "EnvPhysics", "UnitParams", "ENV_ID", "ENV_ID_V0", "register_envs"]

ENV_ID = "bigend/BearingWear-v1"
#: The previous version, kept unchanged (:mod:`envs.v0`).
ENV_ID_V0 = "bigend/BearingWear-v0"


def register_envs() -> None:
    """Register the environments unless already registered."""
    if ENV_ID not in registry:
        register(
            id=ENV_ID,
            entry_point="envs.bearing_wear:BearingWearEnv",
            vector_entry_point="envs.vector:BearingWearVectorEnv",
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
