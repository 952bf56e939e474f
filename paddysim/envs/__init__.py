"""Gymnasium environments on the paddysim world: ``paddysim/PaddyAvoid-v0``.

Importing this package only registers the id, and cheaply: no PyBullet, no torch, and not
gymnasium itself (about 0.25 s with numpy). Where gymnasium is already imported the id is
registered at once; otherwise a one-shot import hook registers it the moment gymnasium's
own import finishes, so ``import paddysim, gymnasium`` and ``import gymnasium, paddysim``
both give a ``gymnasium.make("paddysim/PaddyAvoid-v0")`` that works. The env class loads
when ``gymnasium.make`` first builds one, through the registry's entry point string.
``PaddyAvoidEnv`` and ``default_config`` are importable from here, lazily.
"""

from __future__ import annotations

import sys
import threading
from types import ModuleType
from typing import Any

ENV_ID = "paddysim/PaddyAvoid-v0"
ENTRY_POINT = "paddysim.envs.paddy_avoid:PaddyAvoidEnv"


def register_envs() -> None:
    """Register ``paddysim/PaddyAvoid-v0`` with gymnasium (idempotent). Also the target of
    the ``gymnasium.envs`` entry point for gymnasium versions that load plugins."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point=ENTRY_POINT)


class _ThenRegister:
    """gymnasium's own loader, which calls :func:`register_envs` once the package has run;
    the module keeps the original loader afterwards. (Plain classes, not ``importlib.abc``'s:
    that module alone costs about 15 ms at start-up.)"""

    def __init__(self, loader: Any) -> None:
        self._loader = loader

    def __getattr__(self, name: str):
        if name == "_loader":
            raise AttributeError(name)
        return getattr(self._loader, name)

    def create_module(self, spec: Any) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        try:
            self._loader.exec_module(module)
        finally:
            module.__loader__ = self._loader
            if module.__spec__ is not None:
                module.__spec__.loader = self._loader
        register_envs()


class _RegisterWhenGymnasiumLoads:
    """A one-shot ``sys.meta_path`` entry: finds ``gymnasium`` as the other finders would and
    wraps its loader in :class:`_ThenRegister`; every other name is left to them."""

    def find_spec(self, fullname: str, path=None, target=None):
        if fullname != "gymnasium":
            return None
        _remove_hook()
        for finder in list(sys.meta_path):
            find = getattr(finder, "find_spec", None)
            spec = find(fullname, path, target) if find is not None else None
            if spec is not None:
                if spec.loader is not None:
                    spec.loader = _ThenRegister(spec.loader)
                return spec
        return None


_HOOK = _RegisterWhenGymnasiumLoads()
_HOOK_LOCK = threading.Lock()


def _remove_hook() -> None:
    with _HOOK_LOCK:
        if _HOOK in sys.meta_path:
            sys.meta_path.remove(_HOOK)


def _register_now_or_on_import() -> None:
    """Register now where gymnasium is imported, else when it is (see the module doc)."""
    if "gymnasium" in sys.modules:
        register_envs()
        return
    with _HOOK_LOCK:
        if _HOOK not in sys.meta_path:
            sys.meta_path.insert(0, _HOOK)


def __getattr__(name: str):
    if name == "PaddyAvoidEnv":
        from paddysim.envs.paddy_avoid import PaddyAvoidEnv

        return PaddyAvoidEnv
    if name == "default_config":
        from paddysim.envs.config import default_config

        return default_config
    raise AttributeError(f"module 'paddysim.envs' has no attribute {name!r}")


_register_now_or_on_import()
