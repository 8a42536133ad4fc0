"""Hydra composition of ``conf/``, shared by the CLI, the studies and the batch launcher.

``conf/`` stays at the top level of the repository and ships in the wheel as the package
``aofstsm.conf`` (``pyproject.toml`` maps it with setuptools' ``package-dir``), so it is found
through the package — ``pkg://aofstsm.conf`` for Hydra, :mod:`importlib.resources` for a path —
from a wheel outside the repository and from the editable checkout alike.

This module imports neither the CLI nor :mod:`aofstsm.study`: both import it, so neither imports
the other for composition.
"""

from __future__ import annotations

import importlib.resources

from omegaconf import DictConfig, OmegaConf

from aofstsm import budget, objective, schema
from aofstsm.config import ConfigError, RunConfig, from_dict, validate

#: The package that holds ``conf/`` (config groups and ``experiment=`` presets).
CONF_MODULE = "aofstsm.conf"
#: Hydra's name for it (``@hydra.main(config_path=...)``, search paths).
CONF_PATH = f"pkg://{CONF_MODULE}"


def conf_dir() -> str:
    """The directory of ``conf/`` on this installation (site-packages or the checkout)."""
    return str(importlib.resources.files(CONF_MODULE))


schema.register()


def split_app_config(data: dict) -> tuple[RunConfig, dict]:
    """A composed plain config → (validated :class:`RunConfig`, app keys such as ``resume``)."""
    data = dict(data)
    data.pop("hydra", None)
    app = {key: data.pop(key, default) for key, (_, default) in schema.APP_KEYS.items()}
    app["objective"] = objective.from_app(app["objective"])  # ConfigError names objective.<key>
    limit = app.get("memory_budget")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit <= 0):
        raise ConfigError(
            "memory_budget", limit, "null (80 % of the available memory) or bytes > 0"
        )
    config = validate(from_dict(data))
    if limit is not None:
        # The key's budget, checked here too, so the CLI refuses before compiling (exit 2).
        problem = budget.run_problem(config, limit)
        if problem is not None:
            raise ConfigError(*problem)
    return config, app


def to_run_config(cfg: DictConfig) -> RunConfig:
    """Hydra's composed config → validated :class:`RunConfig` (raises ConfigError)."""
    return split_app_config(OmegaConf.to_container(cfg, resolve=True))[0]


def compose(overrides=(), with_hydra: bool = False) -> DictConfig:
    """Compose ``conf/config.yaml`` with ``overrides``, inside or outside a running Hydra app."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    kwargs = {
        "config_name": "config",
        "overrides": list(overrides),
        "return_hydra_config": with_hydra,
    }
    if GlobalHydra.instance().is_initialized():
        return hydra_compose(**kwargs)
    with initialize_config_module(config_module=CONF_MODULE, version_base=None):
        return hydra_compose(**kwargs)
