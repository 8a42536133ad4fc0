"""Hydra composition of ``conf/``, shared by the CLI, the studies and the batch launcher.

``conf/`` stays at the top level of the repository and ships in the wheel as the package
``aofstsm.conf`` (``pyproject.toml`` maps it with setuptools' ``package-dir``), so it is found
through the package — ``pkg://aofstsm.conf`` for Hydra, :mod:`importlib.resources` for a path —
from a wheel outside the repository and from the editable checkout alike.

This module imports neither the CLI nor :mod:`aofstsm.study`: both import it, so neither imports
the other for composition.
"""

from __future__ import annotations

import copy
import importlib.resources

from omegaconf import DictConfig, OmegaConf

from aofstsm.app import schema
from aofstsm.config.tree import ConfigError, RunConfig, from_dict, validate
from aofstsm.engine import budget
from aofstsm.tuning import objective

#: The package that holds ``conf/`` (config groups and ``experiment=`` presets).
CONF_MODULE = "aofstsm.conf"
#: Hydra's name for it (``@hydra.main(config_path=...)``, search paths).
CONF_PATH = f"pkg://{CONF_MODULE}"


def conf_dir() -> str:
    """The directory of ``conf/`` on this installation (site-packages or the checkout)."""
    return str(importlib.resources.files(CONF_MODULE))


schema.register()


def grid_fixed_config(master: DictConfig) -> dict:
    """The fixed config of a sweep's grid (:func:`aofstsm.results.store.fixed_config`), the
    identity that ``grid.json`` records and every launch into the directory must match.

    ``master`` is the launch's config as Hydra composes it without the sweep overrides (the
    launcher's config; ``multirun.yaml``): its task config, less every key its overrides
    (``hydra.overrides.task``) sweep and every key a tuning sweeper searches
    (``hydra.sweeper.params``). The batch sweeper and launcher and the task function under
    a stock launcher all take it from here, so one grid has one identity whichever ran it.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from aofstsm.results import store

    hydra = master.get("hydra") or {}
    overrides = hydra.get("overrides", {}).get("task") or []
    task = OmegaConf.to_container(overrides, resolve=False) if overrides else []
    swept = [
        o.key_or_group
        for o in OverridesParser.create().parse_overrides([str(x) for x in task])
        if o.is_sweep_override()
    ]
    params = hydra.get("sweeper", {}).get("params") or {}
    swept += [str(k) for k in params]
    data = {k: v for k, v in OmegaConf.to_container(master, resolve=False).items() if k != "hydra"}
    return store.fixed_config(data, swept)


def claim_sweep_grid(root, master: DictConfig) -> None:
    """Record the grid's identity (:func:`grid_fixed_config`) in ``root/grid.json`` at the
    first launch, or check it; before any work. A directory that holds another grid (or
    whose lock or file cannot be had) ends the command in one line, exit status 1, the line
    the batch launcher gives (:func:`aofstsm.results.store.claim_grid`)."""
    import sys
    from pathlib import Path

    from aofstsm.results import store

    root = Path(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
        store.claim_grid(root, grid_fixed_config(master))
    except (store.GridMismatch, store.DirectoryLocked, store.DatasetWriteError) as err:
        print(f"aofstsm: {err}", file=sys.stderr)
        sys.exit(1)


def unvalidated(data: dict) -> RunConfig | None:
    """A refused job's config as far as it is known, unvalidated (None when even its types or
    member names are wrong): its ``invalid`` row then names its members and values
    (``controller.kind``, ...), under the batch launcher and the basic one alike."""
    try:
        return from_dict({k: v for k, v in data.items() if k not in schema.APP_KEYS})
    except ConfigError:
        return None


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
    """Compose ``conf/config.yaml`` with ``overrides``, inside or outside a running Hydra app.

    Without the ``hydra`` node, the configs of one set of group choices are composed once per
    process (:func:`_compose_by_groups`): a study composes a few hundred runs that differ only
    in values, and Hydra's composition (the defaults tree, every YAML file read) took ~0.1 s
    each, most of the paper study's time once its kernels are cached.
    """
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        return _compose(list(overrides), with_hydra)
    with initialize_config_module(config_module=CONF_MODULE, version_base=None):
        return _compose(list(overrides), with_hydra)


def _compose(overrides: list[str], with_hydra: bool) -> DictConfig:
    from hydra import compose as hydra_compose

    if not with_hydra:
        cfg = _compose_by_groups(overrides)
        if cfg is not None:
            return cfg
    return hydra_compose(config_name="config", overrides=overrides, return_hydra_config=with_hydra)


def search_path_key() -> tuple:
    """Where compositions come from now: the running Hydra app's config search path, or
    ``conf/`` alone outside an app (what a cache of compositions must be keyed by)."""
    from hydra.core.global_hydra import GlobalHydra

    if not GlobalHydra.instance().is_initialized():
        return (CONF_PATH,)
    loader = GlobalHydra.instance().hydra.config_loader
    return tuple(
        (element.provider, element.path) for element in loader.get_search_path().config_search_path
    )


#: Composed configs by (config search path, group-choice overrides); never handed out, copied.
_by_groups: dict[tuple, DictConfig] = {}
_BY_GROUPS_MAX = 64


def _compose_by_groups(overrides: list[str]) -> DictConfig | None:
    """``overrides`` composed as Hydra does, from a cached composition of their group choices.

    Hydra composes the defaults list from the overrides that choose a config group
    (``controller=fonftsm``, ``experiment=paper``), then applies the others (``T=2``,
    ``controller.N=[0.5,5.0]``, ``+key=v``, ``~key``) to the composed config in struct mode,
    in order. Here the first part is cached and the second is Hydra's own step
    (``ConfigLoaderImpl._apply_overrides_to_config``) on a copy, so the result is Hydra's.
    ``None`` (compose as usual) for what this does not cover: sweeps, ``hydra.`` overrides, an
    override Hydra would refuse (its own path then gives its own error), or a Hydra without
    these internals. ``tests/test_compose.py`` compares both paths on every preset.
    """
    try:
        from hydra._internal.config_loader_impl import ConfigLoaderImpl
        from hydra.core.global_hydra import GlobalHydra
        from hydra.core.override_parser.overrides_parser import OverridesParser

        loader = GlobalHydra.instance().hydra.config_loader
        repo = loader.repository
        parsed = OverridesParser.create().parse_overrides(overrides)
        groups, values = [], []
        for override in parsed:
            if override.is_sweep_override() or override.is_hydra_override():
                return None
            is_group = repo.group_exists(override.key_or_group)
            if isinstance(override.value(), dict) or not is_group:
                values.append(override)
            else:
                groups.append(override.input_line)
        key = (search_path_key(), tuple(groups))
        base = _by_groups.get(key)
        if base is None:
            from hydra import compose as hydra_compose

            base = hydra_compose(config_name="config", overrides=groups)
            if len(_by_groups) >= _BY_GROUPS_MAX:
                _by_groups.pop(next(iter(_by_groups)))
            _by_groups[key] = base
        cfg = copy.deepcopy(base)
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        return cfg
    except Exception:  # any doubt: Hydra's own path, with its own error if the input is bad
        return None
