"""Composing the jobs of a sweep exactly as Hydra does, sharing the work between jobs.

Composing a job through Hydra costs tens of milliseconds, more than a short run. Jobs whose
overrides differ only in config values (not in config-group choices or ``hydra.*``) are
therefore composed once per group choice and get their values applied with Hydra's own override
code (``ConfigLoaderImpl._apply_overrides_to_config``, pinned by
``tests/test_dependency_internals.py``): the same result, a hundredth of the cost. A job whose
config refers to Hydra's runtime (``${hydra:...}``) is composed in full.

Used by the batch launcher (:mod:`hydra_plugins.aofstsm_batch.launcher`). NOTE: no ``from
__future__ import annotations`` in this package: Hydra's plugin scan executes its modules again
in place, where dataclasses cannot resolve string annotations.
"""

import copy
import re

from omegaconf import DictConfig, OmegaConf, open_dict

_HYDRA_INTERPOLATION = re.compile(r"\$\{[^}]*hydra")
#: ``key=<float literal>`` as a tuning sweeper writes it (``controller.k1=12.16``, ``x=1e-05``).
_FLOAT_OVERRIDE = re.compile(
    r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)=([+-]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)$"
)


def float_override(line: str, config_loader=None):
    """The Override Hydra's parser makes of ``key=<float literal>`` (a literal with a point or
    an exponent), built directly — the grammar costs ~2 ms a line, and every trial of a tuning
    sweeper brings new ones; None for any other line."""
    from hydra.core.override_parser.types import Override, OverrideType, ValueType

    m = _FLOAT_OVERRIDE.match(line)
    if m is None or not any(c in m[2] for c in ".eE"):
        return None
    return Override(
        type=OverrideType.CHANGE,
        key_or_group=m[1],
        value_type=ValueType.ELEMENT,
        _value=float(m[2]),
        input_line=line,
        config_loader=config_loader,
    )


def task_part(config: DictConfig) -> DictConfig:
    """The config without its ``hydra`` node, keeping node types and the struct flag (as
    Hydra's ``run_job`` does; ``masked_copy`` would drop the types of top-level values)."""
    task = copy.deepcopy(config)
    with open_dict(task):
        del task["hydra"]
    return task


def one_line(err: BaseException) -> str:
    """An exception and its cause on one line (OmegaConf's cause names the full key)."""
    text = f"{type(err).__name__}: {err}"
    if err.__cause__ is not None and str(err.__cause__) not in text:
        text += f": {err.__cause__}"
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


class Composer:
    """Composes jobs exactly as Hydra does, sharing the work between jobs.

    Three paths, cheapest first:

    - *values*: the job's value overrides are plain ``key=value`` changes on a base without
      interpolations. Each distinct override is applied once, with Hydra's own code, to a copy
      of the base (type checks, struct checks and conversions included: ``T=1`` becomes 1.0,
      ``controller.beta=abc`` fails); a job is then its base's plain dict with those values set.
    - *copy*: other value overrides (``+key``, ``++key``, ``~key``, dicts): a copy of the base
      with the job's overrides applied by Hydra's code.
    - *full*: an override whose value is an interpolation (``seed=${hydra:job.num}``), or a base
      that refers to Hydra's runtime: Hydra's ``load_sweep_config`` for this job alone.

    The base of a job is composed once per distinct set of structural overrides (group choices
    and ``hydra.*``), with ``load_sweep_config``.
    """

    def __init__(self, hydra_context, master: DictConfig):
        from hydra._internal.config_loader_impl import ConfigLoaderImpl
        from hydra.core.override_parser.overrides_parser import OverridesParser
        from hydra.core.override_parser.types import OverrideType

        self.loader = hydra_context.config_loader
        self.master = master
        self.apply = ConfigLoaderImpl._apply_overrides_to_config
        self.parser = OverridesParser.create(config_loader=self.loader)
        self.change = OverrideType.CHANGE
        self.bases: dict[tuple, tuple] = {}
        self._parsed: dict[str, tuple] = {}
        self._effects: dict[tuple, tuple] = {}
        self._scratch: dict[tuple, DictConfig] = {}
        self._key_structural: dict[str, bool] = {}  # a plain key=value line's key: structural?

    def _parse(self, line: str):
        """``(override, structural?, simple?, interpolated?)`` of one override, parsed once."""
        hit = self._parsed.get(line)
        if hit is None:
            o = float_override(line, self.loader)
            if o is None:
                (o,) = self.parser.parse_overrides([line])
            structural = (
                o.is_hydra_override()
                or o.package is not None
                or self.loader.repository.group_exists(o.key_or_group)
            )
            interpolated = _has_interpolation(o.value())
            simple = o.type == self.change and not isinstance(o.value(), dict)
            hit = self._parsed[line] = (o, structural, simple, interpolated)
        return hit

    def is_structural(self, line: str) -> bool:
        """Whether an override line is structural (a config-group choice, ``hydra.*`` or a
        package override): its job then has a base of its own."""
        return self._parse(line)[1]

    def resumes(self, overrides) -> bool:
        """Whether a job's overrides ask for ``resume=true`` (the last such line counts)."""
        lines = [self._parse(o)[0] for o in overrides if o.startswith("resume=")]
        return bool(lines) and lines[-1].value() is True

    def group(self, overrides) -> tuple | None:
        """The structural overrides of a job whose config is a function of its overrides text
        on the *values* path (a resume groups finished jobs by them:
        :meth:`aofstsm.sweep.runner.SweepState.known_finished`); None for a job composed job by
        job (an interpolated override, a base with interpolations)."""
        structural = []
        for line in overrides:
            # Parsing every distinct override (seed=123456) costs a millisecond: a plain
            # key=value line is judged by its key, parsed once; anything else is parsed.
            key, eq, value = line.partition("=")
            plain = eq and "${" not in value and key[:1] not in "+~" and "@" not in key
            if plain and key in self._key_structural:
                is_structural = self._key_structural[key]
            else:
                _, is_structural, _, interpolated = self._parse(line)
                if interpolated:
                    return None
                if plain:
                    self._key_structural[key] = is_structural
            if is_structural:
                structural.append(line)
        structural = tuple(structural)
        _, _, slow, plain_base = self._base(structural)
        return None if slow or plain_base is None else structural

    def _base(self, structural: tuple):
        base = self.bases.get(structural)
        if base is None:
            config = self.loader.load_sweep_config(self.master, list(structural))
            task = task_part(config)
            hydra_cfg = OmegaConf.masked_copy(config, ["hydra"])
            text = OmegaConf.to_yaml(task, resolve=False)
            slow = bool(_HYDRA_INTERPOLATION.search(text))
            plain = None if "${" in text else OmegaConf.to_container(task, resolve=False)
            base = self.bases[structural] = (task, hydra_cfg, slow, plain)
        return base

    def _effect(self, structural: tuple, task: DictConfig, o):
        """The value one simple override leaves at its key (or the error it raises)."""
        key = (structural, o.input_line)
        hit = self._effects.get(key)
        if hit is None:
            # A tuning sweeper's overrides are all distinct (key=<float>): a scalar key is set
            # on one scratch copy per base and set back, instead of a deep copy each.
            scratch = self._scratch.get(structural)
            if scratch is None:
                scratch = self._scratch[structural] = copy.deepcopy(task)
            old = OmegaConf.select(scratch, o.key_or_group, default=None)
            scalar = old is not None and not OmegaConf.is_config(old)
            try:
                job = scratch if scalar else copy.deepcopy(task)
                self.apply([o], job)
                node = OmegaConf.select(job, o.key_or_group)
                if OmegaConf.is_config(node):
                    node = OmegaConf.to_container(node, resolve=False)
                hit = (node, None)
            except Exception as err:
                hit = (None, err)
            finally:
                if scalar:
                    OmegaConf.update(scratch, o.key_or_group, old, merge=False)
            self._effects[key] = hit
        if hit[1] is not None:
            raise hit[1]
        return copy.deepcopy(hit[0])

    def full(self, overrides, num):
        """The job's full config through Hydra (sets the job number like the basic launcher)."""
        from hydra.core.hydra_config import HydraConfig

        config = self.loader.load_sweep_config(self.master, list(overrides))
        with open_dict(config):
            config.hydra.job.id = num
            config.hydra.job.num = num
        HydraConfig.instance().set_config(config)
        return config

    def compose(self, overrides, num):
        """``(task config or None, resolved plain dict, hydra config)`` of one job.

        The task config (a DictConfig) is None on the *values* path; the launcher makes it
        from the plain dict when it is needed.
        """
        parsed = [self._parse(line) for line in overrides]
        structural = tuple(p[0].input_line for p in parsed if p[1])
        values = [(p[0], p[2]) for p in parsed if not p[1]]
        task, hydra_cfg, slow, plain = self._base(structural)
        if slow or any(p[3] for p in parsed):
            config = self.full(overrides, num)
            job = task_part(config)
            data = OmegaConf.to_container(job, resolve=True)
            return job, data, OmegaConf.masked_copy(config, ["hydra"])
        keys = [o.key_or_group for o, _ in values]
        nested = any(a != b and b.startswith(a + ".") for a in keys for b in keys)
        if plain is not None and not nested and all(simple for _, simple in values):
            data = copy.deepcopy(plain)
            for o, _ in values:
                _set(data, o.key_or_group, self._effect(structural, task, o))
            return None, data, hydra_cfg
        job = copy.deepcopy(task)
        self.apply([o for o, _ in values], job)
        return job, OmegaConf.to_container(job, resolve=True), hydra_cfg


def _has_interpolation(value) -> bool:
    if isinstance(value, str):
        return "${" in value
    if isinstance(value, dict):
        return any(_has_interpolation(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return any(_has_interpolation(v) for v in value)
    return False


def _set(data: dict, dotted: str, value) -> None:
    *heads, last = dotted.split(".")
    for head in heads:
        data = data[head]
    data[last] = value
