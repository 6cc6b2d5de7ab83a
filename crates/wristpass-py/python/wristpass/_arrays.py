"""Input checks shared by the wrappers: every array goes to the native module as C-contiguous, aligned
float64 (arrays unpickled by Dask can be misaligned)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Tuple, Union

import numpy as np

TomlSource = Union[str, "os.PathLike[str]"]


def as_f64(value: Any, name: str) -> np.ndarray:
    """``value`` as a C-contiguous float64 array, or a ValueError naming ``name``."""
    try:
        return np.require(value, np.float64, ["C", "A"])
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an array of numbers: {e}") from None


def shape_error(name: str, expected: str, got: Tuple[int, ...]) -> ValueError:
    return ValueError(f"{name}: expected shape {expected}, got {got}")


def toml_path(source: TomlSource, name: str) -> Union[Path, None]:
    """The path that ``source`` names, or None when it is TOML text.

    A ``str`` holding a newline or ``=`` is TOML text; any other ``str`` and every ``os.PathLike`` is a path.
    """
    if isinstance(source, os.PathLike):
        return Path(source)
    if isinstance(source, str):
        return None if ("\n" in source or "=" in source) else Path(source)
    raise TypeError(f"{name}: expected TOML text (str) or a path, got {type(source).__name__}")


def read_toml_source(source: TomlSource, name: str) -> Tuple[str, str]:
    """``(text, source name)`` of a TOML text or of the TOML file it names (see :func:`toml_path`)."""
    path = toml_path(source, name)
    if path is None:
        return str(source), "<toml text>"
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except OSError as e:
        raise ValueError(f"{name}: cannot read the TOML file `{path}`: {e}") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{name}: the TOML file `{path}` is not UTF-8: {e}") from None
