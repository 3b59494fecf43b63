"""The configuration and data files shipped inside the package, read with importlib.resources.

The package carries one copy of every shipped file: ``wing_env/configs/<kind>/<name>.yaml``
(scenarios, wings, agent hyperparameters) and ``wing_env/data/validation/*.csv`` (published
values the reproduction report compares with). The repository's top-level ``configs`` folder is a
link to ``wing_env/configs``, so a path such as ``configs/wings/goland.yaml`` in a checkout names
the same file that an installed wheel reads through this module.
"""

from __future__ import annotations

from importlib import resources
from typing import TYPE_CHECKING

from wing_env.config import ConfigError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

__all__ = ["CONFIG_KINDS", "config_dir", "config_file", "config_names", "config_text", "data_file"]

#: Kinds of shipped configuration: the sub-folders of ``wing_env/configs``.
CONFIG_KINDS = ("agents", "scenarios", "wings")


def config_dir(kind: str) -> Traversable:
    """The shipped folder ``wing_env/configs/<kind>`` (a readable resource).

    Raises
    ------
    ConfigError
        Unknown kind (the message lists the allowed ones).
    """
    if kind not in CONFIG_KINDS:
        raise ConfigError(f"config kind = {kind!r}: allowed {', '.join(CONFIG_KINDS)}")
    return resources.files("wing_env") / "configs" / kind


def config_names(kind: str) -> tuple[str, ...]:
    """Names (file stems) of the shipped configurations of one kind, sorted.

    Parameters
    ----------
    kind : {"agents", "scenarios", "wings"}
        Sub-folder of ``wing_env/configs``.

    Returns
    -------
    tuple of str
        For example ``("goland", "paper")`` for ``"wings"``.
    """
    folder = config_dir(kind)
    return tuple(
        sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))
    )


def config_file(kind: str, name: str) -> Traversable:
    """The shipped file ``wing_env/configs/<kind>/<name>.yaml`` (a readable resource).

    Raises
    ------
    ConfigError
        Unknown kind or name (the message lists the shipped names).
    """
    names = config_names(kind)
    if name not in names:
        raise ConfigError(f"{kind} config = {name!r}: unknown; allowed: {', '.join(names)}")
    return config_dir(kind) / f"{name}.yaml"


def config_text(kind: str, name: str) -> str:
    """The text of the shipped file ``wing_env/configs/<kind>/<name>.yaml`` (UTF-8)."""
    return config_file(kind, name).read_text(encoding="utf-8")


def data_file(name: str) -> Traversable:
    """A shipped published-data file ``wing_env/data/validation/<name>`` (e.g. ``table4.csv``).

    Raises
    ------
    FileNotFoundError
        No such file in the package.
    """
    path = resources.files("wing_env") / "data" / "validation" / name
    if not path.is_file():
        raise FileNotFoundError(f"validation data {name!r} is not in the package")
    return path
