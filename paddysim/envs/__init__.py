"""Gymnasium environments on the paddysim world: ``paddysim/PaddyAvoid-v0``.

Importing this package only registers the id (cheap: no PyBullet, no torch); the env class
loads when ``gymnasium.make`` first builds one, through the registry's entry point string.
``PaddyAvoidEnv`` and ``default_config`` are importable from here, lazily.
"""

from __future__ import annotations

ENV_ID = "paddysim/PaddyAvoid-v0"
ENTRY_POINT = "paddysim.envs.paddy_avoid:PaddyAvoidEnv"


def register_envs() -> None:
    """Register ``paddysim/PaddyAvoid-v0`` with gymnasium (idempotent). Also the target of
    the ``gymnasium.envs`` entry point for gymnasium versions that load plugins."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point=ENTRY_POINT)


def __getattr__(name: str):
    if name == "PaddyAvoidEnv":
        from paddysim.envs.paddy_avoid import PaddyAvoidEnv

        return PaddyAvoidEnv
    if name == "default_config":
        from paddysim.envs.config import default_config

        return default_config
    raise AttributeError(f"module 'paddysim.envs' has no attribute {name!r}")


register_envs()
