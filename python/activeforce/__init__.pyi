"""Type stubs of the activeforce package (the functions are documented in __init__.py)."""

import os
from pathlib import Path
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
STAGES: Tuple[str, ...]
PROVENANCE_KEY: str

PathLike = Union[str, os.PathLike[str]]
IdArray = Union[npt.NDArray[np.uint32], npt.NDArray[np.int32], npt.NDArray[np.int64], Sequence[int]]
FloatArray = Union[npt.NDArray[np.float64], npt.NDArray[np.float32], Sequence[float]]
PointArray = Union[npt.NDArray[np.float64], npt.NDArray[np.float32], Sequence[Sequence[float]]]
Box = Union[float, Tuple[float, float], Sequence[float]]

class Diagram(NamedTuple):
    dim: npt.NDArray[np.uint32]
    birth: npt.NDArray[np.float64]
    death: npt.NDArray[np.float64]
    essential: npt.NDArray[np.bool_]
    birth_edge: npt.NDArray[np.int64]
    death_edge: npt.NDArray[np.int64]

class Neighbours(NamedTuple):
    i: npt.NDArray[np.uint32]
    j: npt.NDArray[np.uint32]
    dx: npt.NDArray[np.float64]
    dy: npt.NDArray[np.float64]

class RandomGraph(NamedTuple):
    n: int
    i: npt.NDArray[np.uint32]
    j: npt.NDArray[np.uint32]
    w: npt.NDArray[np.float64]
    positions: npt.NDArray[np.float64]
    box: float
    cutoff: float

class RunResult(NamedTuple):
    out: Path
    stages: List[Dict[str, Any]]

def persistence(n: int, i: IdArray, j: IdArray, w: FloatArray, keep_zero_length: bool = False) -> Diagram: ...
def topo_loss(
    n: int,
    i: IdArray,
    j: IdArray,
    w: FloatArray,
    beta: Tuple[int, int] = (1, 0),
    eps: float = 1e-4,
    normalise: bool = True,
) -> Tuple[float, npt.NDArray[np.float64]]: ...
def match_loss(
    n: int, i: IdArray, j: IdArray, w: FloatArray, target: FloatArray
) -> Tuple[float, npt.NDArray[np.float64]]: ...
def neighbours(positions: PointArray, box: Box, cutoff: float) -> Neighbours: ...
def read_trajectory(path: Union[str, "os.PathLike[str]"], box: Box) -> Dict[str, npt.NDArray[Any]]: ...

class EgnnModel:
    def __init__(self, path: Union[str, "os.PathLike[str]"]) -> None: ...
    @property
    def label(self) -> str: ...
    def forward(
        self, theta: FloatArray, i: IdArray, j: IdArray, dx: FloatArray, dy: FloatArray
    ) -> Dict[str, npt.NDArray[Any]]: ...
    def weights(self) -> Dict[str, Any]: ...
def descriptors(
    n: int,
    i: IdArray,
    j: IdArray,
    w: FloatArray,
    positions: Optional[PointArray] = None,
    theta: Optional[FloatArray] = None,
    box: Optional[Box] = None,
    seed: int = 0,
    *,
    forces: Optional[PointArray] = None,
    node_metrics: bool = False,
    edge_metrics: bool = False,
    louvain_seeds: int = 5,
) -> Dict[str, Any]: ...
def random_geometric_graph(
    n: int, mean_degree: float = 28.0, weights: str = "smooth", seed: int = 7
) -> RandomGraph: ...
def run(
    scene: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    stages: Optional[Sequence[str]] = None,
    force: bool = False,
) -> RunResult: ...
def load(out: PathLike = "out", tables: Optional[Sequence[str]] = None) -> Dict[str, Any]: ...
