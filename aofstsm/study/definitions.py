"""From a ``conf/experiment/`` preset to labelled, validated runs."""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass
from functools import lru_cache

from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from aofstsm import family
from aofstsm.app.compose import compose, search_path_key, to_run_config
from aofstsm.config.tree import RunConfig

#: Short names for swept values in run labels that are no family member's (a member's is the
#: ``LABEL`` it declares, :func:`aofstsm.family.labels`).
_PRETTY_VALUES = {("noise", "none"): "no noise", ("noise", "paper"): "noise"}


def _pretty(key: str, value: str) -> str | None:
    """A swept value's short name: a controller's or observer's label, else one of
    :data:`_PRETTY_VALUES`, else None."""
    if key in ("controller", "observer"):
        return family.labels(key).get(value, value)
    return _PRETTY_VALUES.get((key, value))


@dataclass(frozen=True)
class StudyRun:
    """One run of a study: its label, the overrides that make it, its config and axis level."""

    label: str
    case: str
    overrides: tuple[str, ...]
    config: RunConfig
    axis: str | None = None
    level: float | None = None


def _compose(overrides, with_hydra=False):
    """Compose ``conf/`` with overrides (:func:`aofstsm.app.compose.compose`)."""
    return compose(overrides, with_hydra)


def _sweep_values(key: str, value: str) -> list[str]:
    parsed = OverridesParser.create().parse_overrides([f"{key}={value}"])[0]
    if parsed.is_sweep_override():
        return [str(v) for v in parsed.sweep_string_iterator()]
    return [parsed.get_value_element_as_str()]


def _label(pairs) -> str:
    parts = []
    controller = observer = None
    for key, value in pairs:
        if key == "controller":
            controller = _pretty(key, value)
        elif key == "observer":
            observer = _pretty(key, value)
        elif _pretty(key, value) is not None:
            parts.append(_pretty(key, value))
        else:
            name = key.split(".")[-1].replace("beta", "β").replace("nu", "ν")
            parts.append(f"{name} = {value}")
    head = " ".join(x for x in (controller, f"({observer})" if observer else None) if x)
    return ", ".join(x for x in [head, *parts] if x) or "run"


def study_settings(name: str, overrides=()) -> dict:
    """The ``study`` node of a preset, as plain data (a fresh copy per call: composed once per
    process, search path and arguments, as a study with parts asks for each part's several
    times)."""
    return copy.deepcopy(_study_settings(name, tuple(overrides), search_path_key()))


@lru_cache(maxsize=64)
def _study_settings(name: str, overrides: tuple[str, ...], where: tuple) -> dict:
    cfg = _compose([f"experiment={name}", *overrides])
    if cfg.get("study") is None:
        raise ValueError(f"experiment = {name!r} is not a study preset (it sets no 'study' node)")
    return OmegaConf.to_container(cfg.study, resolve=True)


def expand_study(name: str, overrides=()) -> list[StudyRun]:
    """Every run of study ``name`` with the user's ``overrides`` applied to each.

    A preset lists its runs either as a ``hydra.sweeper.params`` grid (the same grid a
    ``--multirun`` would launch) or as ``study.cases`` (label → overrides) crossed with each of
    ``study.axes`` (keys scaled by levels). Expanded once per process and arguments (a study
    with parts expands each part to plan its kernels, then to run it).
    """
    return list(_expand_study(name, tuple(overrides), search_path_key()))


@lru_cache(maxsize=64)
def _expand_study(name: str, overrides: tuple[str, ...], where: tuple) -> tuple[StudyRun, ...]:
    return tuple(_expand(name, overrides))


def _seeds(value) -> list[int]:
    """``study.seeds``: a count n (seeds 0 … n−1), a list of seeds, or nothing (no replicates)."""
    if value is None:
        return []
    if isinstance(value, bool) or not isinstance(value, (int, list)):
        raise ValueError(f"study.seeds = {value!r} is not allowed: a count n ≥ 1 or a list of ints")
    seeds = list(range(value)) if isinstance(value, int) else value
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise ValueError(f"study.seeds = {value!r} is not allowed: a count n ≥ 1 or a list of ints")
    return seeds


def _expand(name: str, overrides) -> list[StudyRun]:
    base = [f"experiment={name}", *overrides]
    cfg = _compose(base, with_hydra=True)
    settings = OmegaConf.to_container(cfg.study, resolve=True) if cfg.get("study") else None
    if settings is None:
        raise ValueError(f"experiment = {name!r} is not a study preset (it sets no 'study' node)")
    if settings.get("kind") == "claims":  # paired samples per side (aofstsm.study.compare)
        from aofstsm.study.compare import claim_runs

        return [StudyRun(*fields) for fields in claim_runs(name, settings, tuple(base))]
    if settings.get("kind") == "stability":  # grids of cells (aofstsm.study.stability)
        from aofstsm.study.stability import map_runs

        seeds = _seeds(settings.get("seeds", 1))
        return [StudyRun(*fields) for fields in map_runs(settings, tuple(base), seeds)]
    runs: list[StudyRun] = []
    if settings.get("cases"):
        # ``study.seeds: n``: each point n times, over noise seeds 0 … n−1. One composition
        # per case: an axis level and the seed are value overrides of the composed case (no
        # group choice, no interpolation), which ``RunConfig.replace`` applies as Hydra would.
        seeds = _seeds(settings.get("seeds")) or [None]
        for case, case_overrides in settings["cases"].items():
            ov = (*base, *case_overrides)
            case_config = to_run_config(_compose(ov))
            if not settings.get("axes"):
                config = case_config
                for seed in seeds:
                    if seed is None:
                        runs.append(StudyRun(case, case, ov, config))
                    else:
                        label, extra = f"{case}, seed = {seed}", (*ov, f"seed={seed}")
                        runs.append(StudyRun(label, case, extra, config.replace(seed=seed)))
            for axis, spec in (settings.get("axes") or {}).items():
                for level in spec["levels"]:
                    values = {k: b * level for k, b in zip(spec["keys"], spec["base"], strict=True)}
                    ov = (*base, *case_overrides, *(f"{k}={v!r}" for k, v in values.items()))
                    config = case_config.replace(**values)
                    label = f"{case}, {axis} = {level}"
                    for seed in seeds:
                        if seed is None:
                            runs.append(StudyRun(label, case, ov, config, axis, float(level)))
                            continue
                        runs.append(
                            StudyRun(
                                f"{label}, seed = {seed}",
                                case,
                                (*ov, f"seed={seed}"),
                                config.replace(seed=seed),
                                axis,
                                float(level),
                            )
                        )
        return runs
    params = OmegaConf.to_container(cfg.hydra.sweeper.params, resolve=True) or {}
    keys = list(params)
    values = [_sweep_values(k, str(params[k])) for k in keys]
    for combo in itertools.product(*values):
        pairs = list(zip(keys, combo, strict=True))
        ov = (*base, *(f"{k}={v}" for k, v in pairs))
        label = _label(pairs)
        runs.append(StudyRun(label, label, ov, to_run_config(_compose(ov))))
    return runs
