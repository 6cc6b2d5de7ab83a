"""The per-cycle SAS controller (``wristpass::Controller``): one :meth:`Controller.update` per control cycle,
for people who drive their own loop or simulator."""

from __future__ import annotations

import threading
from typing import Iterator, NamedTuple, Optional

import numpy as np

from . import _native
from ._arrays import TomlSource, as_count, run_arguments

#: Segment indices beyond this are no segment of any program (and would not fit the native index).
_MAX_INDEX = 2**63 - 1


class ControllerStep(NamedTuple):
    """What one control cycle commanded.

    Attributes:
        status: ``nominal`` (the nominal IK), ``active`` (orientation being modified),
            ``bounds-infeasible`` (degraded: the joint bounds may be exceeded this cycle), ``ik-failed`` or
            ``invalid-sample`` (the joints are held; see ``error``), ``finished`` (the final joints, again).
        k: program sample index.
        t: time of the sample (s).
        s: arc length on its segment (m).
        segment: segment index.
        q: commanded joints (rad), ``(6,)``.
        qd: joint velocities, backward difference (rad/s), ``(6,)``.
        qdd: joint accelerations (rad/s²), ``(6,)``.
        theta: orientation deviation θ̃ applied (rad).
        active: the SAS modified the orientation.
        started_segment: this cycle started a segment (its first sample); the first segment is started by
            the constructor.
        lookahead_running: a spread look-ahead is still under way.
        lookahead_samples: samples the spread look-ahead simulated in this cycle (at most
            ``samples_per_cycle``; 0 without it).
        planned_segment: this cycle ran the singularity detector and the paper's plan of a segment (the one
            it started, or the next one planned ahead with ``samples_per_cycle``); such a cycle simulates no
            look-ahead sample.
        error: the message of ``ik-failed`` / ``invalid-sample``, else None.
    """

    status: str
    k: int
    t: float
    s: float
    segment: int
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    theta: float
    active: bool
    started_segment: bool
    lookahead_running: bool
    lookahead_samples: int
    planned_segment: bool
    error: Optional[str]


class Controller:
    """The SAS of one trajectory file, driven by one :meth:`update` per control cycle (every
    :attr:`sample_time` seconds), as a robot controller or a simulator would.

    ``source``, ``predictive``, ``sas`` and ``samples_per_cycle`` are those of :func:`wristpass.run`
    (``samples_per_cycle=N``: the look-ahead runs at most N simulated samples per cycle, spread over the
    cycles after a segment starts). The whole program through :meth:`update` gives the joints of
    :func:`wristpass.run`. Each :meth:`update` releases the GIL.

    A controller may be shared between threads: its calls are serialized by a lock (a call waits for the
    one under way to return), so the cycles stay in order whichever thread asks for them.
    """

    __slots__ = ("_native", "_lock")

    def __init__(
        self,
        source: TomlSource,
        predictive: bool = False,
        *,
        sas: bool = True,
        samples_per_cycle: Optional[int] = None,
    ) -> None:
        self._native = _native.Controller(*run_arguments(source, predictive, sas, samples_per_cycle))
        # The native controller is borrowed mutably while `update` runs without the GIL: another thread's
        # call would fail with "Already borrowed"; the lock makes it wait instead.
        self._lock = threading.Lock()

    def update(self) -> ControllerStep:
        """One control cycle: the next sample of the program through the SAS.

        Raises ``ValueError`` only if the controller has stopped (a segment that cannot be started).
        """
        with self._lock:
            status, k, t, s, segment, (q, qd, qdd), theta, active, flags, error = self._native.update()
        started, planned, running, samples = flags
        return ControllerStep(
            status, k, t, s, segment, q, qd, qdd, theta, active, started, running, samples, planned, error
        )

    def __iter__(self) -> Iterator[ControllerStep]:
        """:meth:`update` until the program is finished (the ``finished`` step is not yielded)."""
        while True:
            step = self.update()
            if step.status == "finished":
                return
            yield step

    @property
    def sample_time(self) -> float:
        """The control cycle: the program's sample time (s)."""
        with self._lock:
            return self._native.sample_time

    @property
    def sample_count(self) -> int:
        """Samples (cycles) in the program."""
        with self._lock:
            return self._native.sample_count

    @property
    def sample_index(self) -> int:
        """Program sample index of the next cycle."""
        with self._lock:
            return self._native.sample_index

    @property
    def finished(self) -> bool:
        """Every sample has been commanded."""
        with self._lock:
            return self._native.finished

    @property
    def joints(self) -> np.ndarray:
        """The last commanded joints (rad), ``(6,)``."""
        with self._lock:
            return self._native.joints

    @property
    def lookahead_segment(self) -> Optional[int]:
        """The segment whose spread look-ahead is under way, or None."""
        with self._lock:
            return self._native.lookahead_segment

    def prediction(self, index: int) -> Optional[dict]:
        """The prediction of segment ``index`` once started, else None: ``manageability``
        (``no-singularity``, ``manageable``, ``unmanageable``, ``not-checked``), the plan's ``theta`` (rad)
        and ``activation_distance`` (m) (None without a singularity), and the look-ahead's ``cycles``.

        ``index`` is an int >= 0 (a ValueError otherwise); one past the program's segments gives None."""
        index = as_count(index, "index", 0)
        if index > _MAX_INDEX:
            return None
        with self._lock:
            p = self._native.prediction(index)
        if p is None:
            return None
        manageability, theta, activation, cycles = p
        return {"manageability": manageability, "theta": theta, "activation_distance": activation, "cycles": cycles}
