"""fascicle: the fascicle (fibre) arrangement of a skeletal muscle from its 3D surface.

The muscle is filled with tetrahedra, Laplace's equation is solved between the two tendon
attachments (potential 1 on the origin, 0 on the insertion, no flux through the rest of the
surface), and streamlines of the gradient are traced: those are the fascicles.

    import fascicle
    result = fascicle.run("biceps-cut.stl", seeds=2000)
    print(result.metrics["length_mm"]["mean"])
    points = result.fascicles[0]           # (k, 3) float64, one fascicle
    result.write("out")                    # the files of `fascicle run -o out`

Options are the command line's flags as keyword arguments (``cell_size=1.5`` for
``--cell-size 1.5``, ``no_tubes=True`` for ``--no-tubes``, a list for a repeatable flag);
``fascicle run --help`` lists them all. Errors raise :class:`FascicleError` (a ``ValueError``)
with the message the command line prints; Ctrl-C interrupts a long run with
``KeyboardInterrupt`` and writes nothing.
"""

from __future__ import annotations

import json
import os
from functools import cached_property
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import FascicleError

__all__ = [
    "FascicleError",
    "Surface",
    "Mesh",
    "Field",
    "Fascicles",
    "Traced",
    "Result",
    "mesh",
    "read_mesh",
    "solve",
    "trace",
    "read_surface",
    "phantom",
    "run",
    "__version__",
]

__version__: str = _native.version()

PathLike = Union[str, "os.PathLike[str]"]
Progress = Callable[[str, int, int], Any]


def _floats(data: bytes, columns: int = 0) -> np.ndarray:
    a = np.frombuffer(data, dtype="<f8").astype(np.float64)
    return a.reshape(-1, columns) if columns else a


def _ints(data: bytes, columns: int = 0) -> np.ndarray:
    a = np.frombuffer(data, dtype="<i8").astype(np.int64)
    return a.reshape(-1, columns) if columns else a


def _words(options: Dict[str, Any]) -> List[str]:
    """Keyword options as command-line words: ``cell_size=2`` -> ``--cell-size 2``."""
    words: List[str] = []
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            words.append(flag)
        elif isinstance(value, (list, tuple)):
            for item in value:
                words += [flag, str(item)]
        else:
            words += [flag, str(value)]
    return words


class Surface:
    """A triangle surface: the muscle as it is given to :func:`run`.

    ``Surface(vertices, faces, groups=None)``: ``vertices`` is ``(n, 3)`` float64, ``faces``
    ``(m, 3)`` integer indices into it, ``groups`` an optional ``{name: face indices}`` dict
    (faces in no group are in the unnamed group), usable as ``origin="group:NAME"``.
    Bad input (NaN coordinates, an index out of range) raises :class:`FascicleError`.
    """

    def __init__(self, vertices: Any, faces: Any, groups: Optional[Dict[str, Any]] = None):
        v = np.ascontiguousarray(vertices, dtype="<f8")
        f = np.ascontiguousarray(faces, dtype="<i8")
        if v.ndim != 2 or v.shape[1] != 3:
            raise FascicleError(f"surface: vertices must have shape (n, 3), not {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise FascicleError(f"surface: faces must have shape (m, 3), not {f.shape}")
        face_groups = None
        names = None
        if groups:
            names = [""] + list(groups)
            fg = np.zeros(len(f), dtype="<i8")
            for k, name in enumerate(groups, start=1):
                idx = np.asarray(groups[name], dtype=np.int64)
                if idx.size and (idx.min() < 0 or idx.max() >= len(f)):
                    raise FascicleError(f"surface: group {name!r} names a face out of range")
                fg[idx] = k
            face_groups = fg.tobytes()
        self._native = _native.NativeSurface(v.tobytes(), f.tobytes(), face_groups, names)

    @classmethod
    def _wrap(cls, native: Any) -> "Surface":
        s = cls.__new__(cls)
        s._native = native
        return s

    @cached_property
    def vertices(self) -> np.ndarray:
        """``(n, 3)`` float64 vertex positions."""
        return _floats(self._native.vertices(), 3)

    @cached_property
    def faces(self) -> np.ndarray:
        """``(m, 3)`` int64 triangles (vertex indices)."""
        return _ints(self._native.triangles(), 3)

    @cached_property
    def groups(self) -> Dict[str, np.ndarray]:
        """``{name: face indices}`` of the named face groups."""
        fg = _ints(self._native.face_groups())
        names = self._native.group_names()
        return {n: np.flatnonzero(fg == k) for k, n in enumerate(names) if n}

    def inspect(self) -> Dict[str, Any]:
        """The surface's checks as a dict: the keys of ``fascicle inspect --json`` (watertight,
        holes, non-manifold edges, volume, principal axes, what ``auto`` would choose, ...)."""
        return json.loads(self._native.inspect_json())

    def repair(self, **options: Any) -> "Surface":
        """The surface repaired as ``fascicle repair`` does (weld, drop bad triangles, orient
        outward, fill holes; ``cut=["z<=240"]``, ``smooth=N``, ``components="all"``,
        ``no_fill=True``). The repair report is the new surface's ``repair_report`` dict."""
        native, report = self._native.repair(_words(options))
        s = Surface._wrap(native)
        s.repair_report = json.loads(report)
        return s

    def __repr__(self) -> str:
        return f"Surface({len(self.vertices)} vertices, {len(self.faces)} faces)"


def read_surface(path: PathLike) -> Surface:
    """Reads a surface file: STL (ASCII or binary), OBJ, PLY, VTK, VTP or a Gmsh MSH triangle
    surface (its physical surfaces become groups). Raises :class:`FascicleError` on an
    unreadable file."""
    return Surface._wrap(_native.read_surface(os.fspath(path)))


def phantom(name: str, resolution: Optional[int] = None) -> Surface:
    """A built-in phantom muscle surface in millimetres: ``cylinder``, ``spindle``, ``lbend``,
    ``biceps``, ``biceps-whole``, ``bipennate`` or ``fan`` (see ``fascicle phantom --help``).
    ``resolution`` is about how many edges run across the belly."""
    return Surface._wrap(_native.phantom(name, resolution))


class Mesh:
    """A tetrahedral mesh: ``nodes`` ``(n, 3)`` float64, ``tets`` ``(k, 4)`` int64 (positively
    oriented), ``boundary_faces`` ``(f, 3)`` int64 (outward) and ``boundary_labels`` ``(f,)``
    int64 (0 free surface, 1 origin, 2 insertion).

    ``Mesh(nodes, tets, origin_faces, insertion_faces)`` makes one from your own arrays: tets
    in either orientation, and the boundary triangles of each attachment in any order (the
    rest of the boundary is free). :func:`mesh` and :func:`read_mesh` make one too; ``report``
    is the mesher's report (None for a mesh read or given).
    """

    def __init__(self, nodes: Any, tets: Any, origin_faces: Any, insertion_faces: Any):
        native = _native.mesh_from_arrays(
            np.ascontiguousarray(nodes, dtype="<f8").tobytes(),
            np.ascontiguousarray(tets, dtype="<i8").tobytes(),
            np.ascontiguousarray(origin_faces, dtype="<i8").tobytes(),
            np.ascontiguousarray(insertion_faces, dtype="<i8").tobytes(),
        )
        self._load(native)

    @classmethod
    def _wrap(cls, native: Any) -> "Mesh":
        m = cls.__new__(cls)
        m._load(native)
        return m

    def _load(self, native: Any) -> None:
        self._native = native
        nodes, tets, faces, labels = native.mesh_arrays()
        self.nodes: np.ndarray = _floats(nodes, 3)
        self.tets: np.ndarray = _ints(tets, 4)
        self.boundary_faces: np.ndarray = _ints(faces, 3)
        self.boundary_labels: np.ndarray = _ints(labels)
        report = getattr(native, "report_json", None)
        self.report: Optional[Dict[str, Any]] = json.loads(report()) if report else None

    def __repr__(self) -> str:
        return f"Mesh({len(self.nodes)} nodes, {len(self.tets)} tets)"


class Field:
    """A solved field: ``mesh`` (:class:`Mesh`), ``potential`` ``(n,)`` and ``gradient``
    ``(n, 3)`` per node, ``cell_gradient`` and ``fiber`` (unit ``-grad u``) ``(k, 3)`` per
    tet, and ``report`` (the solver's report: iterations, residual, ...)."""

    def __init__(self, native: Any):
        self._native = native
        potential, gradient, cell_gradient, fiber = native.field_arrays()
        self.potential: np.ndarray = _floats(potential)
        self.gradient: np.ndarray = _floats(gradient, 3)
        self.cell_gradient: np.ndarray = _floats(cell_gradient, 3)
        self.fiber: np.ndarray = _floats(fiber, 3)

    @cached_property
    def mesh(self) -> Mesh:
        return Mesh._wrap(self._native)

    @cached_property
    def report(self) -> Dict[str, Any]:
        return json.loads(self._native.report_json())

    def __repr__(self) -> str:
        return f"Field({len(self.potential)} nodes)"


class Fascicles(Sequence[np.ndarray]):
    """The traced fascicles, in seed order. ``points`` ``(m, 3)`` float64 holds every point of
    every line; line ``i`` is ``points[offsets[i]:offsets[i + 1]]``, also ``fascicles[i]``.
    ``potential`` and ``arc_length`` are ``(m,)`` per point, ``lengths`` per line, and
    ``terminations`` says per line how it ended (``reached_insertion``, ``left_volume``,
    ``stalled``, ``too_long``)."""

    def __init__(self, native: Any):
        (points, potential, arc, offsets), terminations = native.fascicle_arrays()
        self.points: np.ndarray = _floats(points, 3)
        self.potential: np.ndarray = _floats(potential)
        self.arc_length: np.ndarray = _floats(arc)
        self.offsets: np.ndarray = _ints(offsets)
        self.terminations: List[str] = list(terminations)

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(i)
        return self.points[self.offsets[i] : self.offsets[i + 1]]

    def __iter__(self) -> Iterator[np.ndarray]:
        return (self[i] for i in range(len(self)))

    @property
    def lines(self) -> List[np.ndarray]:
        """Every fascicle as its own ``(k, 3)`` array (views into ``points``)."""
        return list(self)

    @property
    def lengths(self) -> np.ndarray:
        """``(lines,)`` float64: each fascicle's length (its last arc length)."""
        ends = self.offsets[1:] - 1
        out = np.zeros(len(self))
        nonempty = self.offsets[1:] > self.offsets[:-1]
        out[nonempty] = self.arc_length[ends[nonempty]]
        return out

    def __repr__(self) -> str:
        return f"Fascicles({len(self)} lines, {len(self.points)} points)"


class Result:
    """What :func:`run` computed. ``mesh`` (:class:`Mesh`), ``potential`` ``(n,)`` and
    ``gradient`` ``(n, 3)`` per node, ``cell_gradient`` and ``fiber`` (unit ``-grad u``)
    ``(k, 3)`` per tet, ``fascicles`` (:class:`Fascicles`), ``metrics`` (the fascicle metrics
    dict of report.json) and ``report`` (report.json without its outputs part).
    ``write(outdir)`` writes the files of ``fascicle run``."""

    def __init__(self, native: Any):
        self._native = native

    @cached_property
    def _field(self) -> Field:
        return Field(self._native)

    @property
    def mesh(self) -> Mesh:
        return self._field.mesh

    @property
    def potential(self) -> np.ndarray:
        return self._field.potential

    @property
    def gradient(self) -> np.ndarray:
        return self._field.gradient

    @property
    def cell_gradient(self) -> np.ndarray:
        return self._field.cell_gradient

    @property
    def fiber(self) -> np.ndarray:
        return self._field.fiber

    @cached_property
    def fascicles(self) -> Fascicles:
        return Fascicles(self._native)

    @cached_property
    def metrics(self) -> Dict[str, Any]:
        return json.loads(self._native.metrics_json())

    @cached_property
    def report(self) -> Dict[str, Any]:
        return json.loads(self._native.report_json())

    def write(self, outdir: PathLike, force: bool = False) -> Dict[str, Any]:
        """Writes the outputs of ``fascicle run`` (those its ``outputs`` option chose) and
        report.json into ``outdir``, which appears complete or not at all; an existing folder
        is replaced only with ``force=True``. Returns report.json as a dict."""
        return json.loads(self._native.write(os.fspath(outdir), force))

    def to_pyvista(self) -> Any:
        """``(grid, lines)``: the mesh as a ``pyvista.UnstructuredGrid`` with ``potential``,
        ``gradient`` and ``fiber`` arrays, and the fascicles as a ``pyvista.PolyData``. Needs
        pyvista."""
        import pyvista as pv  # noqa: PLC0415 - optional

        tets = self.mesh.tets
        cells = np.hstack([np.full((len(tets), 1), 4), tets]).ravel()
        types = np.full(len(tets), pv.CellType.TETRA, dtype=np.uint8)
        grid = pv.UnstructuredGrid(cells, types, self.mesh.nodes)
        grid.point_data["potential"] = self.potential
        grid.point_data["gradient"] = self.gradient
        grid.cell_data["fiber"] = self.fiber
        f = self.fascicles
        counts = np.diff(f.offsets)
        starts = f.offsets[:-1]
        lines = np.concatenate(
            [np.concatenate([[c], np.arange(s, s + c)]) for s, c in zip(starts, counts)]
        ) if len(f) else np.zeros(0, dtype=np.int64)
        poly = pv.PolyData(f.points, lines=lines)
        poly.point_data["potential"] = f.potential
        poly.point_data["arc_length"] = f.arc_length
        return grid, poly

    def to_meshio(self) -> Any:
        """The mesh as a ``meshio.Mesh`` (tetra cells, ``potential`` and ``gradient`` point
        data, ``fiber`` cell data). Needs meshio."""
        import meshio  # noqa: PLC0415 - optional

        return meshio.Mesh(
            self.mesh.nodes,
            [("tetra", self.mesh.tets)],
            point_data={"potential": self.potential, "gradient": self.gradient},
            cell_data={"fiber": [self.fiber]},
        )

    def __repr__(self) -> str:
        m = self.report["fascicles"]
        return (
            f"Result({self.report['mesh']['tets']} tets, {m['seeded']} fascicles seeded, "
            f"{m['reached_insertion']} reached the insertion)"
        )


def _specs(flag: str, value: Union[str, Sequence[str]]) -> List[str]:
    values = [value] if isinstance(value, str) else list(value)
    if values == ["auto"]:
        return []
    words: List[str] = []
    for v in values:
        words += [flag, v]
    return words


def run(
    surface: Union[Surface, PathLike],
    origin: Union[str, Sequence[str]] = "auto",
    insertion: Union[str, Sequence[str]] = "auto",
    *,
    progress: Optional[Progress] = None,
    output: Optional[PathLike] = None,
    force: bool = False,
    **options: Any,
) -> Result:
    """Runs the whole chain of ``fascicle run`` on a surface (a :class:`Surface` or a file
    path): repair, attach, mesh, solve, trace and measure. Returns a :class:`Result`.

    ``origin``/``insertion`` are attachment specs as on the command line (``"auto"``,
    ``"top"``, ``"group:NAME"``, ``"cut:1"``, ``"tip:2"``, ``"file:bone.stl"``, ...; a list
    for several regions). Other options are the flags of ``fascicle run --help`` as keyword
    arguments: ``seeds=2000``, ``cell_size=1.5``, ``resolution=40``, ``grading="off"``,
    ``scale=1000``, ``outputs=["fascicles.vtp", "field.vtu"]``, ...

    ``progress(stage, done, total)`` is called from the calling thread as the work advances.
    With ``output``, the files of ``fascicle run -o OUTPUT`` are written too (``force=True`` to
    replace an existing folder). The work runs without the GIL; Ctrl-C raises
    ``KeyboardInterrupt`` and leaves nothing written. Errors raise :class:`FascicleError`.
    """
    words: List[str] = []
    native_surface = None
    if isinstance(surface, Surface):
        native_surface = surface._native
        words.append("<arrays>")
    else:
        words.append(os.fspath(surface))
    words += ["-o", os.fspath(output) if output is not None else "<memory>"]
    words += _specs("--origin", origin) + _specs("--insertion", insertion)
    words += _words(options)
    if output is not None and os.path.exists(output) and not force:
        raise FascicleError(
            f"{os.fspath(output)} already exists; use force=True to replace it (it is kept "
            "until the new results are complete)"
        )
    result = Result(_native.run(native_surface, words, progress))
    if output is not None:
        result.write(output, force=force)
    return result


class Traced:
    """What :func:`trace` made: ``fascicles`` (:class:`Fascicles`), ``metrics`` (the metrics
    dict of report.json) and ``report`` (the tracer's report: seeds, terminations, ...)."""

    def __init__(self, native: Any):
        self._native = native
        self.fascicles = Fascicles(native)
        self.metrics: Dict[str, Any] = json.loads(native.metrics_json())
        self.report: Dict[str, Any] = json.loads(native.report_json())

    def __repr__(self) -> str:
        return f"Traced({len(self.fascicles)} fascicles)"


def mesh(
    surface: Surface,
    origin: Union[str, Sequence[str]] = "auto",
    insertion: Union[str, Sequence[str]] = "auto",
    *,
    progress: Optional[Progress] = None,
    **options: Any,
) -> Mesh:
    """Fills a closed surface with tetrahedra whose boundary faces are labelled origin,
    insertion or free, as ``fascicle mesh`` does (repair the surface first with
    :meth:`Surface.repair` if it has holes). Options are ``fascicle mesh`` flags:
    ``cell_size``, ``resolution``, ``refine``, ``grading``, ``min_cell_size``, ...
    """
    words = _specs("--origin", origin) + _specs("--insertion", insertion) + _words(options)
    return Mesh._wrap(_native.mesh(surface._native, words, progress))


def read_mesh(
    path: PathLike,
    origin: Union[str, Sequence[str]] = "auto",
    insertion: Union[str, Sequence[str]] = "auto",
) -> Mesh:
    """Reads a Gmsh MSH (2.2 or 4.1) tetrahedral mesh. Its physical surfaces named Origin and
    Insertion are the attachments, unless ``origin``/``insertion`` name others
    (``"group:NAME"`` or ``"group:TAG"``)."""
    def specs(value: Union[str, Sequence[str]]) -> List[str]:
        values = [value] if isinstance(value, str) else list(value)
        return [] if values == ["auto"] else values

    return Mesh._wrap(_native.read_mesh(os.fspath(path), specs(origin), specs(insertion)))


def solve(mesh: Mesh, *, progress: Optional[Progress] = None, **options: Any) -> Field:
    """Solves Laplace's equation on a mesh: potential 1 on the origin, 0 on the insertion, no
    flux through the free surface, as ``fascicle solve`` does. Options are its flags
    (``solver="cg"``, ``tolerance=1e-10``, ``bc="flux"``, ``conductivity=[...]``, ...)."""
    return Field(_native.solve(mesh._native, _words(options), progress))


def trace(field: Field, *, progress: Optional[Progress] = None, **options: Any) -> Traced:
    """Traces the fascicles of a solved field from the origin to the insertion and measures
    them, as ``fascicle trace`` does. Options are its flags (``seeds=5000``,
    ``seeding="area"``, ``random_seed=7``, ...)."""
    return Traced(_native.trace(field._native, _words(options), progress))
