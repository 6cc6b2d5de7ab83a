"""Robot models and their kinematics (the compiled ``wristpass::kinematics``), batched on numpy arrays."""

from __future__ import annotations

from typing import Any, List, Optional, Tuple

import numpy as np

from . import _native
from ._arrays import TomlSource, as_f64, as_flag, read_toml_source, shape_error

_ERRORS = ("raise", "nan")


def robots() -> List[str]:
    """The names of the robot presets (``wristpass robots`` on the command line)."""
    return list(_native.robots())


class Robot:
    """A 6-axis robot with a spherical wrist, in the paper's Table-I (modified DH) convention.

    ``Robot(name)`` builds a preset (:func:`robots` lists them); :meth:`from_toml` a custom robot. Joint
    values are radians in the Table-I convention; poses are 4x4 homogeneous TCP transforms in the world
    frame, positions in metres. A robot is immutable and picklable.

    Arrays of joints and poses are numbers: numpy arrays of integers or floats, or lists of real numbers;
    complex, bool, string, bytes, datetime, timedelta and object arrays, and masked arrays with masked
    entries, are a ``ValueError`` naming the argument and the dtype.
    """

    __slots__ = ("_native", "_state")

    def __init__(self, name: str) -> None:
        if not isinstance(name, str):
            raise TypeError(f"name: expected a preset name (str), got {type(name).__name__}")
        self._native = _native.Robot(name)
        self._state: Tuple[str, str, str] = ("preset", name, "")

    @classmethod
    def from_toml(cls, source: TomlSource) -> "Robot":
        """A robot from TOML, in the schema of the ``robot`` entry of trajectory files
        (``docs/trajectory-format.md``): ``robot = "preset"`` or a ``[robot]`` table (``preset`` with
        overrides, or ``l1`` .. ``l5`` in m, ``lower_limits_deg``/``upper_limits_deg``, ``base``, ``tool``).
        A whole trajectory file works too; its other entries are ignored.

        ``source`` is TOML text (a ``str`` holding a newline or ``=``) or a path to a TOML file. Errors are
        ``ValueError`` naming file, line, column and field.
        """
        text, name = read_toml_source(source, "source")
        return cls._from_text(text, name)

    @classmethod
    def _from_text(cls, text: str, source_name: str) -> "Robot":
        robot = cls.__new__(cls)
        robot._native = _native.Robot.from_toml_text(text, source_name)
        robot._state = ("toml", text, source_name)
        return robot

    def __reduce__(self) -> Any:
        return (_rebuild, self._state)

    def __repr__(self) -> str:
        return f"Robot({self.name!r})"

    @property
    def name(self) -> str:
        """The preset name (or the preset a ``[robot]`` table starts from, or ``custom``)."""
        return self._native.name

    @property
    def lengths(self) -> np.ndarray:
        """Table-I lengths L1..L5 (m), shape ``(5,)``."""
        return self._native.lengths

    @property
    def limits(self) -> np.ndarray:
        """Joint position limits (rad, Table-I convention), shape ``(2, 6)``: lower, upper."""
        return self._native.limits

    def fk(self, q: Any) -> np.ndarray:
        """Forward kinematics: joints (rad) ``(6,)`` → TCP pose ``(4, 4)``; ``(n, 6)`` → ``(n, 4, 4)``.

        Positions are in metres, in the world frame (base and tool transforms included).
        """
        a = as_f64(q, "q")
        if a.shape == (6,):
            return self._native.fk_batch(a.reshape(1, 6), True)[0]
        if a.ndim == 2 and a.shape[1] == 6:
            return self._native.fk_batch(a, False)
        raise shape_error("q", "(6,) or (n, 6)", a.shape)

    def ik(
        self,
        T: Any,
        near: Optional[Any] = None,
        *,
        chain: bool = False,
        within_limits: bool = False,
        errors: str = "raise",
    ) -> np.ndarray:
        """Inverse kinematics of TCP poses ``T`` (4x4 homogeneous, world frame, m), verified by FK.

        * ``near=None``: every solution. ``(4, 4)`` → ``(k, 6)`` (k ≤ 8); ``(n, 4, 4)`` → ``(n, 8, 6)``,
          padded with NaN rows (``np.isfinite(sol[:, :, 0]).sum(1)`` counts them). ``within_limits`` keeps
          only the solutions inside the joint limits, each joint turned by whole turns into them where
          its range reaches past ±π (a ±270° wrist).
        * ``near=q`` (rad): the continuity solution, the one nearest to ``q`` with every joint unwrapped by
          2π towards it (the SAS's IK). ``(4, 4)`` with ``q (6,)`` → ``(6,)``; ``(n, 4, 4)`` with ``q``
          ``(6,)`` (one hint for all) or ``(n, 6)`` → ``(n, 6)``. With ``chain=True`` pose i is solved
          near the solution of pose i − 1 (a path; ``q`` is the hint of pose 0).

        Rotations must be orthonormal within 1e-6 (one from float32 data is about 5e-8 off); the IK solves for
        the nearest rotation. Hints finite with ``|q| <= 1000`` rad. A solution is returned only if FK
        reproduces the pose as given (position within 1e-8 m, rotation within 1e-8 plus twice its distance
        from orthonormal).

        ``errors="raise"``: a pose without solution raises :class:`IkError` (a ``ValueError``) naming
        ``T[i]``; ``errors="nan"`` gives NaN rows instead (malformed input still raises ``ValueError``).
        """
        if errors not in _ERRORS:
            raise ValueError(f"errors: expected 'raise' or 'nan', got {errors!r}")
        chain = as_flag(chain, "chain")
        within_limits = as_flag(within_limits, "within_limits")
        nan = errors == "nan"
        t = as_f64(T, "T")
        single = t.shape == (4, 4)
        if single:
            t = t.reshape(1, 4, 4)
        elif not (t.ndim == 3 and t.shape[1:] == (4, 4)):
            raise shape_error("T", "(4, 4) or (n, 4, 4)", t.shape)
        if near is None:
            if chain:
                raise ValueError("chain: needs a hint `near` for the first pose")
            sol = self._native.ik_all_batch(t, within_limits, nan, single)
            if single:
                return sol[0][np.isfinite(sol[0][:, 0])]
            return sol
        if within_limits:
            raise ValueError("within_limits: applies to all solutions (near=None) only")
        q = as_f64(near, "near")
        if single and q.shape != (6,):
            raise shape_error("near", "(6,) for a single pose", q.shape)
        if q.shape == (6,):
            q = q.reshape(1, 6)
        elif not (q.shape == (t.shape[0], 6)) or chain:
            raise shape_error("near", f"(6,) or ({t.shape[0]}, 6) (only (6,) with chain=True)", q.shape)
        out = self._native.ik_near_batch(t, q, chain, nan, single)
        return out[0] if single else out


def _rebuild(kind: str, text: str, source_name: str) -> Robot:
    if kind == "preset":
        return Robot(text)
    return Robot._from_text(text, source_name)
