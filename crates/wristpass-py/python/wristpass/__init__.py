"""wristpass: real-time wrist-singularity avoidance (the SAS of Guarino Lo Bianco and Raineri) for 6-axis
robots with a spherical wrist, from Python.

Units are SI throughout: metres, seconds, radians (joint values in the Table-I convention of the paper's
Table I). Poses are 4x4 homogeneous TCP transforms in the world frame.

* :func:`robots`, :class:`Robot`: presets and custom robots; batched FK and IK on numpy arrays.
* :func:`run`: a TOML trajectory file through the SAS, as ``wristpass run`` does.
* :class:`Controller`: the same SAS driven by one ``update()`` per control cycle, for your own loop.
* :func:`campaign`: the paper's Table II campaign, in this process or on any
  ``concurrent.futures.Executor`` (a ``dask.distributed.Client``, a ``ProcessPoolExecutor``).

See ``docs/python.md`` in the repository.
"""

from ._campaign import CampaignResult, campaign, run_chunk
from ._controller import Controller, ControllerStep
from ._native import IkError
from ._robot import Robot, robots
from ._run import RunResult, example, examples, run

__all__ = [
    "CampaignResult",
    "Controller",
    "ControllerStep",
    "IkError",
    "Robot",
    "RunResult",
    "campaign",
    "example",
    "examples",
    "robots",
    "run",
    "run_chunk",
]
