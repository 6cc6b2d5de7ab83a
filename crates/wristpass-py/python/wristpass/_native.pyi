# Type stubs of the compiled module wristpass._native (crates/wristpass-py/src). Users call the documented
# wrappers in wristpass/__init__.py; these are their native halves. Arrays are float64, C-contiguous.
# `run`, `campaign`, `campaign_plan` and `campaign_chunk` wait for their work in 50 ms slices, the GIL
# released, and run the signal handlers between them: Ctrl-C stops the work at its next job and raises
# KeyboardInterrupt. The module loads numpy's C API when it is imported.
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]

TRAJECTORY_ROW_WIDTH: int
RECORD_COLUMNS: List[str]
CAMPAIGN_OPTIONS: List[str]

class IkError(ValueError):
    """No inverse-kinematics solution for a pose; the message names the argument and index."""

def robots() -> List[str]: ...
def examples() -> List[Tuple[str, str]]: ...

class Robot:
    def __init__(self, name: str) -> None: ...
    @staticmethod
    def from_toml_text(text: str, source_name: str) -> "Robot": ...
    @property
    def name(self) -> str: ...
    @property
    def lengths(self) -> F64: ...
    @property
    def limits(self) -> F64: ...
    def fk_batch(self, q: F64, single: bool) -> F64: ...
    def ik_all_batch(self, t: F64, within_limits: bool, nan_on_error: bool, single: bool) -> F64: ...
    def ik_near_batch(self, t: F64, near: F64, chain: bool, nan_on_error: bool, single: bool) -> F64: ...

class Controller:
    """Not for two threads at once: ``update`` borrows it mutably without the GIL, and a call from another
    thread meanwhile raises RuntimeError ("Already borrowed"); ``wristpass.Controller`` serializes its calls
    with a lock."""
    def __init__(
        self,
        path: Optional[str],
        text: Optional[str],
        source_name: str,
        sas: bool,
        predictive: bool,
        samples_per_cycle: Optional[int],
    ) -> None: ...
    def update(
        self,
    ) -> Tuple[
        str, int, float, float, int, Tuple[F64, F64, F64], float, bool, Tuple[bool, bool, bool, int], Optional[str]
    ]: ...
    @property
    def sample_index(self) -> int: ...
    @property
    def sample_count(self) -> int: ...
    @property
    def sample_time(self) -> float: ...
    @property
    def finished(self) -> bool: ...
    @property
    def joints(self) -> F64: ...
    @property
    def lookahead_segment(self) -> Optional[int]: ...
    def prediction(self, index: int) -> Optional[Tuple[str, Optional[float], Optional[float], int]]:
        """``index`` must fit a usize (the wrapper checks it); None before segment ``index`` starts."""

def run(
    path: Optional[str],
    text: Optional[str],
    source_name: str,
    sas: bool,
    predictive: bool,
    samples_per_cycle: Optional[int],
) -> Dict[str, Any]:
    """Raises KeyboardInterrupt on Ctrl-C (the run stops before its next control cycle)."""

WorkspaceTuple = Tuple[float, int, int, List[int], int, int]

def campaign_defaults() -> Dict[str, Any]: ...
def campaign(options: Dict[str, Any]) -> Tuple[Dict[str, Any], str, str, str, str]:
    """Raises KeyboardInterrupt on Ctrl-C (the workers stop before their next line)."""
def campaign_plan(options: Dict[str, Any]) -> Tuple[F64, List[WorkspaceTuple], List[Tuple[float, int]]]:
    """Raises KeyboardInterrupt on Ctrl-C (the test set stops before its next pose and offset)."""
def campaign_chunk(options: Dict[str, Any], rows: F64) -> Dict[str, Any]:
    """Raises KeyboardInterrupt on Ctrl-C (the trajectories not yet started are skipped)."""
def campaign_table(
    options: Dict[str, Any],
    columns: Dict[str, Any],
    workspace: List[WorkspaceTuple],
    lines_run: List[Tuple[float, int]],
    trajectories: int,
) -> Tuple[str, str, str]: ...
