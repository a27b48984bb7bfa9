"""A sweep (or a tuning) described in a TOML or YAML file.

The file's top-level keys (each optional but for an arm somewhere)::

    seeds = 8                 # the seed axis 0 .. 7 (Monte-Carlo over the perturbations)
    format = "parquet"        # or "csv"

    [base]                    # settings of every run (RunSettings fields)
    arm = "panda"
    duration = 2.0
    payload_spread = 0.0

    [axes]                    # the product: name = [values]
    torque_scale = [1.0, 0.1, 0.01]
    payload = [0.0, 1.0, 2.0]

    [[cases]]                 # explicit runs, each crossed with the axes
    riccati = "warm"
    [[cases]]
    riccati = "preview"
    horizon = 50

    [tune]                    # cartesian-lq tune only (cartesian_lq.sweep.tune)
    target_error_mm = 0.1
    quantile = 0.9
    trials = 40
    search = ["task", "velocity", "torque"]

YAML files (``.yaml``, ``.yml``) hold the same mapping. TOML is read with the standard
library's ``tomllib`` (``tomli`` before Python 3.11), YAML with PyYAML.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from .settings import Grid
from .table import FORMATS

__all__ = ["SweepConfig", "load_config"]

_KEYS = ("base", "axes", "cases", "seeds", "format", "tune")


@dataclass(frozen=True)
class SweepConfig:
    """A configuration file, read.

    Attributes:
        grid: the runs.
        table_format: ``"parquet"`` or ``"csv"``.
        tune: the ``[tune]`` table (keyword arguments of :func:`~cartesian_lq.sweep.tune`
            with ``target_error_mm`` in mm), empty if absent.
        source: the file read.
    """

    grid: Grid
    table_format: str = "parquet"
    tune: Mapping[str, Any] = field(default_factory=dict)
    source: Path | None = None


def _read(path: Path) -> Any:
    suffix = path.suffix.lower()
    if suffix == ".toml":
        if sys.version_info >= (3, 11):
            import tomllib
        else:  # pragma: no cover - Python 3.10
            import tomli as tomllib
        with path.open("rb") as stream:
            try:
                return tomllib.load(stream)
            except tomllib.TOMLDecodeError as error:
                raise ParameterError(f"{path}: not valid TOML: {error}") from error
    if suffix in (".yaml", ".yml"):
        import yaml

        try:
            return yaml.safe_load(path.read_text())
        except yaml.YAMLError as error:
            message = " ".join(str(error).split())
            raise ParameterError(f"{path}: not valid YAML: {message}") from error
    raise ParameterError(f"a sweep configuration is .toml, .yaml or .yml, got {path.name!r}")


def load_config(path: str | Path) -> SweepConfig:
    """Read a sweep configuration (see the module docstring).

    Args:
        path: the TOML or YAML file.

    Raises:
        ParameterError: the file does not exist, does not parse, has an unknown key or
            describes no valid grid (:class:`~cartesian_lq.sweep.settings.Grid`).
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"sweep configuration {str(path)!r} not found")
    values = _read(path)
    if not isinstance(values, Mapping):
        raise ParameterError(f"{path}: the configuration must be a mapping of keys")
    unknown = sorted(set(values) - set(_KEYS))
    if unknown:
        raise ParameterError(
            f"{path}: unknown key(s) {', '.join(unknown)}; the keys are {', '.join(_KEYS)}"
        )
    for name in ("base", "axes", "tune"):
        if not isinstance(values.get(name, {}), Mapping):
            raise ParameterError(f"{path}: [{name}] must be a table of settings")
    cases = values.get("cases", [])
    if not isinstance(cases, list) or not all(isinstance(case, Mapping) for case in cases):
        raise ParameterError(f"{path}: cases must be a list of tables ([[cases]])")
    table_format = values.get("format", "parquet")
    if table_format not in FORMATS:
        raise ParameterError(f"{path}: format must be one of {FORMATS}, got {table_format!r}")
    try:
        grid = Grid(
            base=dict(values.get("base", {})),
            axes={
                name: list(v) if isinstance(v, list) else v
                for name, v in values.get("axes", {}).items()
            },
            cases=[dict(case) for case in cases],
            seeds=values.get("seeds"),
        )
    except ParameterError as error:
        raise ParameterError(f"{path}: {error}") from error
    return SweepConfig(grid, table_format, dict(values.get("tune", {})), path)
