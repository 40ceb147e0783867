"""Type stubs of the extension module ``sph._sph`` (re-exported by ``sph``)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class SphError(Exception):
    """An error of sph: a bad scene, value or file, or a run that stopped."""

def scenes() -> List[str]:
    """The names of the built-in scenes."""

def kernels() -> List[str]:
    """The names of the kernels."""

class Scene:
    """A scene: a built-in one or a file, with overrides, validated."""

    @staticmethod
    def load(name_or_path: str) -> "Scene":
        """A built-in scene by name (see ``scenes()``) or a scene file by path."""
    def set(self, key: str, value: Union[bool, int, float, str, Sequence[Any]]) -> None:
        """Sets a dotted key (``solver.method``, ``wall[0].floating.density``),
        checked as ``sph run --set`` checks it; raises SphError otherwise."""
    @property
    def text(self) -> str:
        """The scene's TOML text, overrides applied."""
    @property
    def name(self) -> str:
        """The name messages give the scene."""
    @property
    def overrides(self) -> List[str]:
        """The overrides set so far, as ``KEY=VALUE``."""
    @property
    def dimension(self) -> int:
        """1, 2 or 3."""
    @property
    def is_gas(self) -> bool:
        """Whether this is a gas scene."""
    @property
    def end_time(self) -> float:
        """The simulated time the scene runs to."""

class Simulation:
    """A simulation of a scene with the engine of ``sph run``, on one rank.

    Fields are numpy arrays in id order (copies); ``velocities`` can be set
    between steps for the fluid."""

    def __init__(self, scene: Scene) -> None: ...
    def step(self, until: Optional[float] = None) -> None:
        """One step towards ``until`` (default: the scene's end time)."""
    def run(
        self,
        until: Optional[float] = None,
        callback: Optional[Callable[["Simulation"], Any]] = None,
        every: int = 1,
    ) -> None:
        """Steps to ``until`` as ``sph run`` does, calling ``callback(sim)`` every ``every`` steps."""
    def diagnostics(self) -> Dict[str, float]:
        """The diagnostics, the row ``sph run`` writes to ``diagnostics.csv``: a liquid's, or a
        gas's kinetic, thermal, potential (self-gravity's) and total energies, momentum and
        particle count."""
    def __len__(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float:
        """The last step taken (0 before the first)."""
    @property
    def steps(self) -> int: ...
    @property
    def dimension(self) -> int: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """``(n, dimension)``."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """``(n, dimension)``; settable for the fluid between steps."""
    @velocities.setter
    def velocities(self, values: npt.NDArray[np.float64]) -> None: ...
    @property
    def densities(self) -> npt.NDArray[np.float64]: ...
    @property
    def pressures(self) -> npt.NDArray[np.float64]: ...
    @property
    def masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def walls(self) -> npt.NDArray[np.bool_]:
        """Wall particles (a liquid) or fixed ones (a gas)."""
    @property
    def accelerations(self) -> npt.NDArray[np.float64]:
        """A liquid's accelerations of the last step, ``(n, dimension)``."""
    @property
    def internal_energies(self) -> npt.NDArray[np.float64]:
        """A gas's specific internal energies."""
    @property
    def smoothing_lengths(self) -> npt.NDArray[np.float64]:
        """A gas's smoothing lengths h (support 2h)."""
    @property
    def alphas(self) -> npt.NDArray[np.float64]:
        """A gas's artificial viscosity coefficients."""
    @property
    def sound_speeds(self) -> npt.NDArray[np.float64]:
        """A gas's sound speeds."""

def density(
    positions: npt.NDArray[np.float64],
    h: float,
    kernel: str = "cubic",
    box: Optional[Sequence[float]] = None,
    masses: Optional[npt.NDArray[np.float64]] = None,
    method: str = "grid",
) -> npt.NDArray[np.float64]:
    """Summation densities of ``positions`` ``(n, d)``; ``h`` is the kernel's
    support radius, ``box`` the sides of a periodic box ``[0, L)``."""

def neighbours(
    points: npt.NDArray[np.float64],
    radius: float,
    box: Optional[Sequence[float]] = None,
    method: str = "grid",
) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """The neighbours within ``radius`` as CSR ``(offsets, indices)``."""

def read_particles(path: Union[str, PathLike[str]]) -> Dict[str, Any]:
    """A CSV, text or PLY snapshot as a dict of arrays."""
