"""Gymnasium environments of big-end bearing wear (ids under ``bigend/``).

Importing this package registers ``bigend/BearingWear-v0`` (idempotently).
"""

from gymnasium.envs.registration import register, registry

from .backend import EnvPhysics, UnitParams
from .bearing_wear import BearingWearEnv

__all__ = ["BearingWearEnv", "EnvPhysics", "UnitParams", "ENV_ID", "register_envs"]

ENV_ID = "bigend/BearingWear-v1"


def register_envs() -> None:
    """Register the environments unless already registered."""
    if ENV_ID not in registry:
        register(
            id=ENV_ID,
            entry_point="envs.bearing_wear:BearingWearEnv",
            vector_entry_point="envs.vector:BearingWearVectorEnv",
            max_episode_steps=1000,
        )


register_envs()
