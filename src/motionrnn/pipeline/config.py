"""Configuration: compose ``conf/`` with Hydra, and read the composed ``params.yaml``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from motionrnn.errors import ConfigError

DEFAULT_CONF_DIR = Path("conf")
DEFAULT_PARAMS = Path("params.yaml")


LAUNCHER_PID = "MOTIONRNN_LAUNCHER_PID"  # set by a sweep for its parallel workers (sweeps.ParentRunCallback)


def register_resolvers() -> None:
    """`${pid:}`: the id of the process that started the run or sweep, so that two runs started in
    the same instant get their own folders (conf/experiment.yaml, hydra.run.dir and sweep.dir).
    A parallel launcher's workers resolve the sweep's folder again: they read the launching
    process's id from the environment it passed them, and so find the same folder."""
    import os

    from omegaconf import OmegaConf

    OmegaConf.register_new_resolver("pid", lambda: int(os.environ.get(LAUNCHER_PID, os.getpid())), replace=True)


def compose(overrides: list[str] | None = None, conf_dir: Path = DEFAULT_CONF_DIR,
            config_name: str = "config") -> dict[str, Any]:
    """Compose conf/<config_name>.yaml with overrides and resolve interpolations, as `dvc exp run`
    does for conf/config.yaml."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from omegaconf import OmegaConf

    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    register_resolvers()
    conf = Path(conf_dir).resolve()
    if not (conf / f"{config_name}.yaml").is_file():
        raise ConfigError(str(conf_dir), f"no {config_name}.yaml there: run from the project's root, where conf/ is")
    cfg = None
    try:
        with initialize_config_dir(str(conf), version_base=None):
            cfg = hydra_compose(config_name=config_name, overrides=overrides or [])
        OmegaConf.resolve(cfg)
    except (HydraException, OmegaConfBaseException) as exc:
        raise _config_error(exc, config_name, cfg) from None
    return OmegaConf.to_container(cfg)


def _unresolvable(cfg, prefix: str = "") -> str | None:
    """The first dotted key of ``cfg`` whose interpolation fails (OmegaConf.resolve does not say)."""
    from omegaconf import DictConfig, ListConfig
    from omegaconf.errors import OmegaConfBaseException

    keys = range(len(cfg)) if isinstance(cfg, ListConfig) else cfg.keys()
    for key in keys:
        name = f"{prefix}[{key}]" if isinstance(cfg, ListConfig) else f"{prefix}{'.' if prefix else ''}{key}"
        try:
            value = cfg[key]
        except OmegaConfBaseException:
            return name
        if isinstance(value, (DictConfig, ListConfig)):
            found = _unresolvable(value, name)
            if found:
                return found
    return None


def _config_error(exc: Exception, config_name: str, cfg=None) -> ConfigError:
    """Hydra's and OmegaConf's several-line messages as one line naming the key (or group)."""
    import re

    from hydra.errors import MissingConfigException, OverrideParseException

    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file and exc.options is not None:
        group, _, name = exc.missing_cfg_file.rpartition("/")
        return ConfigError(group or config_name, f"no option {name!r}; available: {', '.join(exc.options)}")
    message = " ".join(str(exc).split("Config search path:")[0].split())
    key = exc.override if isinstance(exc, OverrideParseException) else getattr(exc, "full_key", None)
    named = re.search(r"override '([^']+)'", message)  # an override of a key that does not exist
    key = key or (named[1] if named else None) or (_unresolvable(cfg) if cfg is not None else None)
    if named and "is not in struct" in message or message.startswith("Could not override"):
        message = f"no such key in conf/ ({message})"
    return ConfigError(key or "overrides", message)


def check_output(path: Path, conf_dir: Path = DEFAULT_CONF_DIR) -> Path:
    """``path`` as the composer's output: a .yaml file outside conf/ (the configuration's own
    sources) that is not DVC's pipeline file; the error names the option."""
    if not str(path) or str(path) == ".":
        raise ConfigError("-o", "needs a file name, e.g. params.yaml")
    path = Path(path)
    if path.is_dir():
        raise ConfigError("-o", f"{path} is a folder: give a file name in it, e.g. {path / 'params.yaml'}")
    if path.suffix not in (".yaml", ".yml"):
        raise ConfigError("-o", f"{path}: the composition is YAML: give a .yaml file name")
    resolved = path.resolve()
    if resolved == Path(conf_dir).resolve() or Path(conf_dir).resolve() in resolved.parents:
        raise ConfigError("-o", f"{path} is in {conf_dir}/, the configuration's sources: write the composition "
                                "elsewhere (params.yaml by default)")
    if path.name in ("dvc.yaml", "dvc.lock") or ".dvc" in resolved.parts:
        raise ConfigError("-o", f"{path} is DVC's own file: write the composition elsewhere (params.yaml by default)")
    return path


def dump_params(path: Path = DEFAULT_PARAMS, overrides: list[str] | None = None, conf_dir: Path = DEFAULT_CONF_DIR) -> None:
    """Compose conf/ into ``path``, validated first (settings.parse): a value no stage would accept
    never reaches params.yaml, where it would stop the first stage that reads it only after the
    stages before it had run."""
    from omegaconf import OmegaConf

    from motionrnn.io.files import atomic_output
    from motionrnn.pipeline.settings import parse

    cfg = compose(overrides, conf_dir)
    _with_told_units(cfg, parse(cfg))
    header = "# Generated from conf/ by `make params`; do not edit (tests/test_config.py checks it).\n"
    with atomic_output(path) as tmp:
        tmp.write_text(header + OmegaConf.to_yaml(cfg), encoding="utf-8")


def _with_told_units(cfg: dict, settings) -> None:
    """Each dataset section of ``cfg`` whose ``unit_mm`` is auto given the number its parsing told
    (data.dataset_config), so that params.yaml holds what the stages use."""
    told = {ds.name: ds.unit_mm for ds in settings.datasets()}
    sections = [cfg.get("dataset"), cfg.get("prediction_dataset"), *(cfg.get("extra_datasets") or {}).values()]
    for ds in sections:
        if isinstance(ds, dict) and ds.get("unit_mm") == "auto":
            ds["unit_mm"] = told[ds["name"]]


def load_params(path: Path = DEFAULT_PARAMS) -> dict[str, Any]:
    """params.yaml as a mapping; a missing file, invalid YAML or anything but a mapping is a
    ConfigError naming the file (and the line, for a YAML error)."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "no such parameters file (run `make params` to compose it from conf/)")
    try:
        with open(path, encoding="utf-8") as f:
            cfg = yaml.safe_load(f)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise ConfigError(str(path), f"not valid YAML{where} ({problem}); recompose it with `make params`") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), f"cannot be read ({exc})") from None
    if not isinstance(cfg, dict):
        got = "empty" if cfg is None else f"a {type(cfg).__name__}"
        raise ConfigError(str(path), f"must be a mapping of sections, got {got}; recompose it with `make params`")
    return cfg


def with_overrides(cfg: dict, overrides: list[str]) -> dict:
    """A copy of cfg with each ``dotted.key=value`` (the value read as YAML) put in; the key must
    exist already, so that a typo is an error rather than a silently ignored setting."""
    import copy

    import yaml

    out = copy.deepcopy(cfg)
    for override in overrides:
        dotted, sep, text = override.partition("=")
        if not sep or not dotted:
            raise ConfigError(override, "an override is KEY=VALUE, e.g. model.cell=gru")
        node, parts = out, dotted.split(".")
        for depth, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                raise ConfigError(".".join(parts[: depth + 1]), "no such key to override")
            if depth < len(parts) - 1:
                node = node[part]
        node[parts[-1]] = yaml.safe_load(text)
    return out


def load_settings(path: Path = DEFAULT_PARAMS, overrides: list[str] = ()):
    """params.yaml (with ``overrides``, as with_overrides) parsed into Settings: what every stage
    starts from."""
    from motionrnn.pipeline.settings import parse

    return parse(with_overrides(load_params(path), list(overrides)))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Compose conf/ into params.yaml")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. resample.fps=30")
    parser.add_argument("-o", "--output", default=str(DEFAULT_PARAMS), help="where to write it (default: %(default)s)")
    args = parser.parse_args(argv)
    from motionrnn.pipeline.stages import run_stage

    run_stage(lambda: dump_params(check_output(args.output), args.overrides))


if __name__ == "__main__":
    main()
