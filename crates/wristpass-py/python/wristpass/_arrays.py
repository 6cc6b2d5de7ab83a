"""Input checks shared by the wrappers: every array goes to the native module as C-contiguous, aligned
float64 (arrays unpickled by Dask can be misaligned)."""

from __future__ import annotations

import numbers
import os
import stat
from pathlib import Path
from typing import Any, Optional, Tuple, Union

import numpy as np

TomlSource = Union[str, "os.PathLike[str]"]


# The largest TOML file read, as the CLI's (`spec/read.rs`, 1 MiB).
MAX_FILE_BYTES = 1 << 20

#: The largest ``samples_per_cycle`` (of ``run``, ``Controller`` and ``campaign``): a billion simulated samples
#: per 2 ms cycle is already the whole look-ahead at once.
MAX_SAMPLES_PER_CYCLE = 10**9


def as_count(value: Any, name: str, low: int, high: Optional[int] = None) -> int:
    """``value`` as an int in [low, high] (an ``int`` or a numpy integer, not a bool), or a ValueError naming
    ``name`` and the value."""
    bound = f">= {low}" if high is None else f">= {low} and <= {high}"
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not integral or value < low or (high is not None and value > high):
        shown = repr(int(value)) if integral else repr(value)
        if len(shown) > 40:
            shown = f"an int of {len(str(abs(int(value))))} digits" if integral else shown[:40] + "..."
        raise ValueError(f"{name}: expected an int {bound}, got {shown}")
    return int(value)

#: The dtype kinds taken as numbers: signed and unsigned integers, floats. Not bool (``True`` is no joint
#: value), complex (numpy would drop the imaginary part), strings, bytes, datetimes, timedeltas or objects
#: (numpy would parse ``"0.1"`` or count days).
NUMERIC_KINDS = "iuf"


def as_f64(value: Any, name: str) -> np.ndarray:
    """``value`` as a C-contiguous float64 array, or a ValueError naming ``name`` (and the dtype).

    Only arrays of integers or floats (dtype kinds ``i``, ``u``, ``f``) and (nested) lists of real Python
    or numpy numbers are taken. Complex, bool, string, bytes, datetime, timedelta and object arrays are
    refused, and so are masked arrays with masked entries (numpy would use the values under the mask).
    """
    try:
        if isinstance(value, np.ma.MaskedArray):
            if np.ma.getmaskarray(value).any():
                raise ValueError(f"{name}: the masked array has masked entries (fill or drop them first)")
            value = np.ma.getdata(value)
        a = value if isinstance(value, np.ndarray) else np.asarray(value)
        kind = a.dtype.kind
        if kind == "c":
            raise ValueError(f"{name}: expected real numbers, got a complex array")
        if kind == "O" and all(
            isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in a.flat
        ):
            # Real numbers numpy could not pack, e.g. ints beyond int64: each must fit in a float64.
            a = np.array([float(v) for v in a.flat], dtype=np.float64).reshape(a.shape)
            kind = "f"
        if kind not in NUMERIC_KINDS:
            raise ValueError(f"{name}: expected an array of numbers, got dtype {a.dtype}")
        return np.require(a, np.float64, ["C", "A"])
    except OverflowError as e:
        raise ValueError(f"{name}: a number does not fit in a float64 ({e})") from None
    except (TypeError, ValueError) as e:
        if str(e).startswith(f"{name}:"):
            raise
        raise ValueError(f"{name}: expected an array of numbers: {e}") from None


def run_arguments(source: "TomlSource", predictive: Any, sas: Any, samples_per_cycle: Any) -> Tuple[Any, ...]:
    """The native `run`'s and `Controller`'s arguments (path, text, text's name, sas, predictive,
    samples_per_cycle), checked: flags are bools, the look-ahead needs the SAS, counts are ints >= 1."""
    path = toml_path(source, "source")
    sas, predictive = as_flag(sas, "sas"), as_flag(predictive, "predictive")
    if predictive and not sas:
        raise ValueError("predictive=True with sas=False: the predictive look-ahead runs the SAS; give one of them")
    if samples_per_cycle is not None:
        samples_per_cycle = as_count(samples_per_cycle, "samples_per_cycle", 1, MAX_SAMPLES_PER_CYCLE)
    return (
        None if path is None else str(path),
        str(source) if path is None else None,
        "<toml text>",
        sas,
        predictive,
        None if samples_per_cycle is None else int(samples_per_cycle),
    )


def as_flag(value: Any, name: str) -> bool:
    """``value`` as a bool, or a TypeError naming ``name``: a string such as ``"False"`` is truthy, so only
    ``bool`` and ``numpy.bool_`` are flags."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name}: expected True or False, got {value!r}")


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
        # A regular file, read up to the CLI's cap and no further (never a FIFO or /dev/zero).
        if not stat.S_ISREG(path.stat().st_mode):
            raise ValueError(f"{name}: `{path}` is not a regular file")
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ValueError(f"{name}: cannot read the TOML file `{path}`: {e}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"{name}: the TOML file `{path}` is larger than {MAX_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8"), str(path)
    except UnicodeDecodeError as e:
        raise ValueError(f"{name}: the TOML file `{path}` is not UTF-8: {e}") from None
