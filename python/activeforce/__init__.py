"""activeforce from Python: the fast stages of the active-matter pipeline over numpy arrays.

* :func:`persistence` -- exact persistent homology (dims 0 and 1, mod 2) of the flag
  complex of a weighted graph, superlevel filtration, with the edges that create and
  destroy each bar.
* :func:`topo_loss` and :func:`match_loss` -- the topological losses of the learning
  stage and their gradients with respect to the edge weights (PyTorch:
  :mod:`activeforce.torch`).
* :func:`neighbours` -- periodic neighbour pairs within a cutoff (cell list).
* :func:`descriptors` -- the network descriptors of the ``descriptors`` table, with the
  per-node centralities and per-edge Ollivier-Ricci curvature on request.
* :func:`run` and :func:`load` -- the pipeline (or some of its stages) on a scene, and its
  Parquet tables as pandas DataFrames with their provenance.

Arrays are borrowed without a copy when they already have the layout the Rust crates use
(``uint32`` ids, ``float64`` values, C-contiguous); other integer id dtypes, ``float32``
values and strided views are converted explicitly, anything else raises ``ValueError``
naming the argument. Bad input raises ``ValueError`` with the same one-line message the
command-line tools print. Every computation releases the GIL, so Python threads calling
these functions run in parallel. The persistence and loss functions keep their buffers
between calls, one set per calling thread (sized by the largest graph that thread has
seen), so repeated calls on graphs of one size allocate nothing.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__version__: str = _native.__version__

#: The pipeline's stage names, in order (for :func:`run`'s ``stages``).
STAGES: Tuple[str, ...] = tuple(_native.STAGES)

__all__ = [
    "Diagram",
    "EgnnModel",
    "Neighbours",
    "RandomGraph",
    "RunResult",
    "STAGES",
    "descriptors",
    "load",
    "match_loss",
    "neighbours",
    "persistence",
    "random_geometric_graph",
    "read_trajectory",
    "run",
    "topo_loss",
]

PathLike = Union[str, "os.PathLike[str]"]


class Diagram(NamedTuple):
    """A persistence diagram as the ``persistence`` table's columns, one entry per bar.

    Bars are finite H0 by death, essential H0 by creator, then H1 by birth.
    """

    #: Homology dimension, 0 or 1 (``uint32``).
    dim: np.ndarray
    #: Threshold at which the class appears (1 for H0) (``float64``).
    birth: np.ndarray
    #: Threshold at which it dies, <= birth; 0 for essential bars (``float64``).
    death: np.ndarray
    #: True for a class that never dies (``bool``).
    essential: np.ndarray
    #: Edge id (row of the input) whose weight is the birth; -1 for H0 bars (``int64``).
    birth_edge: np.ndarray
    #: Edge id whose weight is the death; -1 for essential bars (``int64``).
    death_edge: np.ndarray


class Neighbours(NamedTuple):
    """Periodic neighbour pairs ``i < j``, sorted by ``(i, j)``."""

    #: Lower particle index (``uint32``).
    i: np.ndarray
    #: Higher particle index (``uint32``).
    j: np.ndarray
    #: Minimum-image r_i - r_j, x (``float64``).
    dx: np.ndarray
    #: Minimum-image r_i - r_j, y (``float64``).
    dy: np.ndarray


class RandomGraph(NamedTuple):
    """A seeded random geometric graph in a periodic box (see :func:`random_geometric_graph`)."""

    n: int
    i: np.ndarray
    j: np.ndarray
    w: np.ndarray
    positions: np.ndarray
    box: float
    cutoff: float


class RunResult(NamedTuple):
    """What :func:`run` did: the run directory and one dict per stage run."""

    out: Path
    stages: List[Dict[str, Any]]


def _array(x: Any) -> Any:
    """numpy arrays pass through untouched (so the Rust side can borrow them); sequences
    become arrays; anything else is left for the Rust side to refuse with ValueError."""
    if isinstance(x, np.ndarray):
        return x
    if isinstance(x, (list, tuple, range)):
        return np.asarray(x)
    return x


def _side(box: Any) -> float:
    """The side of a square periodic box given as a number or as (Lx, Ly) with Lx == Ly."""
    if isinstance(box, (int, float, np.integer, np.floating)):
        return float(box)
    try:
        sides = [float(v) for v in np.asarray(box, dtype=float).ravel()]
    except (TypeError, ValueError):
        raise ValueError(f"box: expected the side of a square box, or (Lx, Ly), got {box!r}") from None
    if len(sides) == 1:
        return sides[0]
    if len(sides) == 2 and sides[0] == sides[1]:
        return sides[0]
    raise ValueError(f"box: only square periodic boxes are supported, got {box!r}")


def persistence(n: int, i: Any, j: Any, w: Any, keep_zero_length: bool = False) -> Diagram:
    """Persistence diagram (dimensions 0 and 1, coefficients mod 2) of the flag complex of a
    weighted graph, in the superlevel filtration.

    Vertices are present from p = 1, edge ``e`` enters at p = ``w[e]``, a triangle at the
    smallest weight of its three edges; ties are broken by edge id, so the pairing is
    unique. Bars have birth >= death; essential bars (one H0 bar per component, and the H1
    classes of the whole complex) die at 0.

    Parameters
    ----------
    n : int
        Node count; ids run over ``0..n``.
    i, j : array_like of int, shape (m,)
        The two ends of each edge (``uint32`` is used without a copy; ``int32``/``int64``
        are converted). Edge id = position in these arrays.
    w : array_like of float, shape (m,)
        Edge weights in [0, 1] (``float64``, or ``float32`` converted).
    keep_zero_length : bool
        Also report bars with birth == death.

    Returns
    -------
    Diagram
        Named tuple of arrays ``dim, birth, death, essential, birth_edge, death_edge``
        with the ``persistence`` table's conventions (-1 where a bar has no birth or death
        edge).

    Raises
    ------
    ValueError
        Arrays of different lengths or wrong dtypes, ids >= n, self-loops, repeated edges,
        weights outside [0, 1] or NaN.

    Examples
    --------
    >>> import numpy as np, activeforce as af
    >>> d = af.persistence(4, [0, 1, 2, 3], [1, 2, 3, 0], np.array([0.9, 0.8, 0.7, 0.6]))
    >>> d.dim.tolist(), d.birth.tolist(), d.essential.tolist()
    ([0, 0, 0, 0, 1], [1.0, 1.0, 1.0, 1.0, 0.6], [False, False, False, True, True])
    """
    return Diagram(*_native.persistence(n, _array(i), _array(j), _array(w), keep_zero_length))


def topo_loss(
    n: int,
    i: Any,
    j: Any,
    w: Any,
    beta: Tuple[int, int] = (1, 0),
    eps: float = 1e-4,
    normalise: bool = True,
) -> Tuple[float, np.ndarray]:
    """The topological loss L_topo = L_0 + L_1 of one snapshot and its gradient dL/dw.

    With the bar lengths l of dimension k sorted decreasingly,
    ``L_k = sum_{r <= beta_k} (1 - l_r^2) + sum_{r > beta_k} l_r^2``; lengths below
    ``eps`` count as zero, the essential H0 bar has length 1 (constant), an essential H1
    bar its birth weight. With the pairing fixed, dl/dw is +1 at a bar's birth edge and
    -1 at its death edge; ties make L piecewise smooth and the fixed tie-breaking picks
    one subgradient.

    Parameters
    ----------
    n, i, j :
        The graph, as for :func:`persistence`.
    w : array_like of float, shape (m,)
        Raw non-negative weights (for example force magnitudes) when ``normalise`` is
        true; filtration values in [0, 1] when it is false.
    beta : (int, int)
        Target Betti numbers (beta_0*, beta_1*).
    eps : float
        Bars shorter than this count as zero; in [0, 1).
    normalise : bool
        Min-max normalise ``w`` first (the learning stage's form) and chain the gradient
        through the normalisation; if every weight is equal the gradient is zero.

    Returns
    -------
    (float, numpy.ndarray)
        The loss and dL/dw per input edge (``float64``, shape (m,)).

    Raises
    ------
    ValueError
        Bad arrays (see :func:`persistence`), negative weights, ``eps`` outside [0, 1),
        negative ``beta``.
    """
    b = tuple(beta)
    if len(b) != 2:
        raise ValueError(f"beta: expected (beta0, beta1), got {beta!r}")
    return _native.topo_loss(n, _array(i), _array(j), _array(w), (int(b[0]), int(b[1])), float(eps), bool(normalise))


def match_loss(n: int, i: Any, j: Any, w: Any, target: Any) -> Tuple[float, np.ndarray]:
    """The learning stage's ``match`` loss: the squared 2-Wasserstein distance between the
    diagram of weights ``w`` and that of weights ``target`` on the same graph, with its
    gradient dL/dw.

    H0 bars are matched by sorted deaths, H1 bars by an optimal matching with the diagonal
    (GUDHI's ``wasserstein_distance(order=2, internal_p=2)``, squared); both diagrams keep
    their zero-length bars. The loss and the gradient are zero when ``w == target``. Scale
    the weights into [0, 1] first (the learning stage divides by a fixed 99th percentile).

    Parameters
    ----------
    n, i, j :
        The graph, as for :func:`persistence`.
    w, target : array_like of float, shape (m,)
        Predicted and true weights in [0, 1].

    Returns
    -------
    (float, numpy.ndarray)
        The loss and dL/dw per input edge.
    """
    return _native.match_loss(n, _array(i), _array(j), _array(w), _array(target))


def neighbours(positions: Any, box: Any, cutoff: float) -> Neighbours:
    """The periodic neighbour pairs within ``cutoff`` (cell list).

    Parameters
    ----------
    positions : array_like of float, shape (N, 2)
        Particle positions; coordinates outside [0, L) are wrapped into the box.
    box : float or (float, float)
        Side L of the square periodic box.
    cutoff : float
        Pairs with minimum-image distance r < cutoff are neighbours; 0 < cutoff < L/2.

    Returns
    -------
    Neighbours
        Named tuple ``i, j, dx, dy``: pairs ``i < j`` sorted by ``(i, j)`` (``uint32``)
        and the minimum-image r_i - r_j (``float64``).

    Raises
    ------
    ValueError
        A cutoff that is not finite, positive and below L/2; NaN positions; wrong shape.
    """
    return Neighbours(*_native.neighbours(_array(positions), _side(box), float(cutoff)))


class EgnnModel:
    """A trained EGNN checkpoint (e.g. ``out/paper/pinn/egnn``), predicting pair forces.

    The forward pass is the Rust one of ``pinn predict --model`` and ``pinn rollout
    --model`` (no burn tensors; f32 matrix products over blocks of each particle's
    neighbours, on the rayon pool: set ``RAYON_NUM_THREADS`` before the first call).

    Parameters
    ----------
    path
        The checkpoint directory.
    """

    def __init__(self, path: PathLike) -> None:
        self._native = _native.EgnnModel(os.fspath(path))

    @property
    def label(self) -> str:
        """``<checkpoint folder>@<training scene>``, the run label of its predictions."""
        return self._native.label

    def forward(self, theta: Any, i: Any, j: Any, dx: Any, dy: Any) -> Dict[str, np.ndarray]:
        """Forces for angles ``theta`` ``[N]`` and the pairs ``i, j`` within the model's
        cutoff with minimum-image ``dx, dy`` = r_i - r_j (e.g. from :func:`neighbours`).

        Returns
        -------
        dict
            ``pair_force`` ``[P, 2]`` (the force on i from j), ``force`` ``[N, 2]``,
            ``interaction`` (sum over j of f_ij) and ``propulsion`` ``[N, 2]``.

        Raises
        ------
        ValueError
            Ids out of range or equal, zero or non-finite separations, unequal lengths.
        """
        return dict(self._native.forward(_array(theta), _array(i), _array(j), _array(dx), _array(dy)))

    def weights(self) -> Dict[str, Any]:
        """The weights (``float32``, ``y = x @ weight + bias``) and the input scaling."""
        return dict(self._native.weights())


def read_trajectory(path: PathLike, box: Any) -> Dict[str, np.ndarray]:
    """Reads a trajectory as the ``particles`` table's pose and force columns.

    The format follows the extension: ``.gsd`` (HOOMD-blue, 2D frames), ``.lammpstrj``,
    ``.dump`` or ``.lammps`` (LAMMPS text dump; ids become 0-based), ``.parquet``, else
    CSV with ``step, id, x, y, theta``. Positions are wrapped into the box; a file that
    carries its own box (GSD, LAMMPS) must have side ``box``.

    Returns
    -------
    dict
        ``step`` (``uint64``), ``id`` (``uint32``), ``x``, ``y``, ``theta``, and the force
        labels ``f_x``, ``f_y`` (NaN where the file has none; LAMMPS ``fx fy``), one
        entry per particle and step.

    Raises
    ------
    ValueError
        With the one-line message naming the file, frame and field: a 3D frame, a box
        other than ``box``, a missing column, a truncated or corrupt file.
    """
    return dict(_native.read_trajectory(os.fspath(path), _side(box)))


def descriptors(
    n: int,
    i: Any,
    j: Any,
    w: Any,
    positions: Any = None,
    theta: Any = None,
    box: Any = None,
    seed: int = 0,
    *,
    forces: Any = None,
    node_metrics: bool = False,
    edge_metrics: bool = False,
    louvain_seeds: int = 5,
) -> Dict[str, Any]:
    """The network descriptors of one graph, named as the columns of the ``descriptors``
    table (NetworkX's conventions unless the analysis crate states otherwise).

    Parameters
    ----------
    n, i, j :
        The graph, as for :func:`persistence` (simple, undirected).
    w : array_like of float, shape (m,)
        Non-negative edge weights (force magnitudes ||f_ij||).
    positions : array_like of float, shape (n, 2), optional
        Node positions: the edge lengths (minimum image when ``box`` is given) give
        ``avg_edge_distance`` and ``distance_variance`` (NaN without positions).
    theta : array_like of float, shape (n,), optional
        Orientation angles: with the pair forces they give ``force_alignment_variance``
        (NaN without). The pair force on ``i`` is ``forces[e]`` when given, else a central
        repulsive force of magnitude ``w[e]`` along r_i - r_j (the simulation's force law
        is central and repulsive), which needs ``positions``.
    box : float or (float, float), optional
        Side of the square periodic box, for the minimum-image edge lengths.
    seed : int
        First Louvain seed (the runs use seed, seed + 1, ...).
    forces : array_like of float, shape (m, 2), optional, keyword-only
        The pair force f_ij on ``i[e]`` from ``j[e]`` (on ``j[e]`` it is -f_ij).
    node_metrics : bool, keyword-only
        Add ``"node_metrics"``: a dict of arrays over nodes, ``degree``, ``clustering``,
        ``closeness``, ``betweenness``, ``eigenvector``, ``katz`` (the ``node_metrics``
        table's columns).
    edge_metrics : bool, keyword-only
        Add ``"edge_metrics"``: a dict of arrays over the input edges, ``i``, ``j``
        (lower end first) and ``ricci`` (Ollivier-Ricci curvature, alpha = 0.5).
    louvain_seeds : int, keyword-only
        Louvain runs per weighting for ``modularity`` and its std (the stage uses 5).

    Returns
    -------
    dict
        ``nodes, edges, mean_degree, median_degree, avg_clustering,
        avg_clustering_weighted, assortativity, spectral_gap, spectral_gap_weighted,
        algebraic_connectivity, modularity, modularity_std, modularity_unweighted,
        modularity_unweighted_std, force_alignment_variance, interaction_strength,
        avg_edge_distance, distance_variance, triangles, avg_shortest_path, connected,
        components, largest_component, rich_club`` (NaN where undefined), plus the metrics
        asked for.

    Raises
    ------
    ValueError
        Bad arrays, ids >= n, self-loops, repeated edges, NaN or negative weights.
    """
    side = None if box is None else _side(box)
    if int(seed) < 0:
        raise ValueError(f"seed = {seed}: must be >= 0")
    if int(louvain_seeds) < 0:
        raise ValueError(f"louvain_seeds = {louvain_seeds}: must be >= 1")
    return _native.descriptors(
        n,
        _array(i),
        _array(j),
        _array(w),
        None if positions is None else _array(positions),
        None if theta is None else _array(theta),
        side,
        int(seed),
        None if forces is None else _array(forces),
        bool(node_metrics),
        bool(edge_metrics),
        int(louvain_seeds),
    )


def random_geometric_graph(n: int, mean_degree: float = 28.0, weights: str = "smooth", seed: int = 7) -> RandomGraph:
    """A seeded random geometric graph: the topology crate's benchmark and test graphs.

    ``n`` uniform points in a periodic square at density 1 (side sqrt(n)), joined when
    their minimum-image distance is below r_c = sqrt(mean_degree / pi). Weights are
    ``"smooth"`` ((1 - r / r_c) + 0.1 u) or ``"uniform"`` (u), u uniform in [0, 1), then
    min-max normalised to [0, 1]. Edges are sorted by (i, j) with i < j.

    Returns
    -------
    RandomGraph
        Named tuple ``n, i, j, w, positions, box, cutoff``.
    """
    if int(seed) < 0:
        raise ValueError(f"seed = {seed}: must be >= 0")
    i, j, w, positions, side, cutoff = _native.random_geometric_graph(n, float(mean_degree), weights, int(seed))
    return RandomGraph(int(n), i, j, w, positions, side, cutoff)


def run(
    scene: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    stages: Optional[Sequence[str]] = None,
    force: bool = False,
) -> RunResult:
    """Runs the pipeline of ``cargo xtask pipeline`` on a scene, or only some of its stages,
    in this process, with a progress bar on stderr (when stderr is a terminal).

    Each stage reads its input tables from the run directory and writes its outputs
    there; a stage whose outputs are up to date (provenance matching the scene and the
    inputs) is skipped. A full run also writes ``pipeline.json`` and the HTML report.

    Parameters
    ----------
    scene : path, optional
        A scene TOML file (for example ``data/scenes/tiny.toml``); the embedded paper scene
        when omitted.
    out : path, optional
        The run directory; ``out/<scene name>`` (as the command uses) when omitted.
    stages : sequence of str, optional
        Stage names from :data:`STAGES` (``simulate``, ``graph``, ``pinn``, ``topology``,
        ``analysis``); they run in pipeline order, each needing its inputs from earlier
        runs. All stages when omitted.
    force : bool
        Run stages even when their outputs are up to date.

    Returns
    -------
    RunResult
        ``out`` (the run directory) and ``stages``: one dict per stage run with
        ``stage``, ``status`` (``ran`` or ``skipped``), ``seconds`` and ``summary``.

    Raises
    ------
    ValueError
        The scene cannot be read or is invalid, or a stage name is unknown.
    RuntimeError
        A stage failed (the message is the command's one-line error), or another process
        holds the run directory.
    """
    chosen = None if stages is None else [str(s) for s in ([stages] if isinstance(stages, str) else stages)]
    out_dir, outcomes = _native.run(
        None if scene is None else os.fspath(scene),
        None if out is None else os.fspath(out),
        chosen,
        bool(force),
    )
    rows = [{"stage": s, "status": st, "seconds": t, "summary": m} for s, st, t, m in outcomes]
    return RunResult(Path(out_dir), rows)


#: Footer metadata key of the provenance JSON in every table the pipeline writes.
PROVENANCE_KEY = "activeforce.provenance"


def load(out: PathLike = "out", tables: Optional[Sequence[str]] = None) -> Dict[str, Any]:
    """The Parquet tables of a run directory as pandas DataFrames.

    Parameters
    ----------
    out : path
        A run directory (the ``out`` of :func:`run`, or ``out/<scene name>`` of the
        command).
    tables : sequence of str, optional
        Table names to read (``particles``, ``edges``, ``persistence``, ...); every
        ``*.parquet`` file of the directory when omitted.

    Returns
    -------
    dict of str to pandas.DataFrame
        One DataFrame per table, by name. ``df.attrs["provenance"]`` holds the table's
        provenance (``stage``, ``crate_version``, ``scene_hash``, ``seed``, ``inputs``: file
        name to BLAKE3 hash), read from the Parquet footer; ``df.attrs["path"]`` the file.

    Raises
    ------
    ImportError
        pandas or pyarrow is not installed (``pip install "activeforce[tables]"``).
    FileNotFoundError
        The directory, or a named table, does not exist.
    """
    try:
        import pandas  # noqa: F401
        import pyarrow.parquet as pq
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"activeforce.load needs pandas and pyarrow ({e}); install them with pip install \"activeforce[tables]\""
        ) from e
    root = Path(out)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such run directory")
    if tables is None:
        paths = sorted(root.glob("*.parquet"))
    else:
        paths = [root / f"{name}.parquet" for name in tables]
        for p in paths:
            if not p.is_file():
                raise FileNotFoundError(f"{p}: no such table")
    frames: Dict[str, Any] = {}
    for p in paths:
        pf = pq.ParquetFile(p)
        meta = pf.metadata.metadata or {}
        raw = meta.get(PROVENANCE_KEY.encode())
        df = pf.read().to_pandas()
        df.attrs["provenance"] = json.loads(raw) if raw is not None else None
        df.attrs["path"] = str(p)
        frames[p.stem] = df
    return frames
