"""Type stubs of the extension module cascade._cascade (python/cascade_module.cpp)."""

from typing import Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(ValueError):
    """Bad input or a run that blew up: the message the command line prints (FILE:LINE: ...)."""

def set_threads(n: int) -> None: ...
def threads() -> int: ...
def neighbors(points: npt.ArrayLike, *, radius: Optional[float] = None, radii: Optional[npt.ArrayLike] = None,
              margin: float = 0.0, periodic: Optional[float] = None, method: str = "uniform",
              sorted: bool = True) -> npt.NDArray[np.int64]:
    """Every pair (i, j), i < j, within radius + margin (or r_i + r_j + margin), sorted: (m, 2) int64."""

class _World:
    def __init__(self, text: Union[str, bytes], name: str, base_dir: str, out: Optional[str], steps: Optional[int],
                 resume: Optional[str], quiet: bool) -> None: ...
    def step(self, n: int = 1) -> None:
        """Advances n steps (frames, stats.csv rows, checkpoints, events and the flow on the way)."""
    def _checkpoint(self) -> str: ...
    def finish(self) -> None:
        """The final checkpoint and the summary lines on stdout, as `cascade run` ends."""
    @property
    def kind(self) -> str: ...
    @property
    def step_count(self) -> int: ...
    @property
    def time(self) -> float:
        """Simulated time [s]."""
    @property
    def dt(self) -> float:
        """Time step [s]."""
    @property
    def steps(self) -> int:
        """The scene's run length [steps]."""
    @property
    def output_dir(self) -> str: ...
    @property
    def gravity(self) -> Tuple[float, float, float]:
        """Gravity [m/s^2]; setting it applies from the next step."""
    @gravity.setter
    def gravity(self, g: Tuple[float, float, float]) -> None: ...
    def _set_velocities(self, ids: npt.NDArray[np.int64], v: npt.NDArray[np.float64]) -> None: ...
    def _set_positions(self, ids: npt.NDArray[np.int64], x: npt.NDArray[np.float64]) -> None: ...
    @property
    def _in_steps(self) -> float: ...
    def _contacts(self) -> dict: ...
    def _fields(self, cell: float, width: float, box: Optional[Tuple[float, ...]]) -> dict: ...

_View = npt.NDArray[np.float64]

class Spheres:
    """Read-only views on the spheres' arrays in storage order; `stamp` changes when it does."""
    def __len__(self) -> int: ...
    x: _View
    y: _View
    z: _View
    vx: _View
    vy: _View
    vz: _View
    wx: _View
    wy: _View
    wz: _View
    fx: _View
    fy: _View
    fz: _View
    tx: _View
    ty: _View
    tz: _View
    radius: _View
    inv_mass: _View
    ids: npt.NDArray[np.uint32]
    material: npt.NDArray[np.int32]
    stamp: int
    positions: _View
    velocities: _View
    spins: _View
    forces: _View
    def index_of(self, ids: npt.ArrayLike) -> npt.NDArray[np.int64]: ...

class Bodies:
    def __len__(self) -> int: ...
    x: _View
    y: _View
    z: _View
    vx: _View
    vy: _View
    vz: _View
    qw: _View
    qx: _View
    qy: _View
    qz: _View
    fx: _View
    fy: _View
    fz: _View
    mass: _View
    ids: npt.NDArray[np.uint32]

class ModelParticles:
    """Read-only copies of a particle model's arrays (taken at each attribute access)."""
    def __len__(self) -> int: ...
    x: _View
    y: _View
    z: _View
    vx: _View
    vy: _View
    vz: _View
    ids: npt.NDArray[np.uint32]
