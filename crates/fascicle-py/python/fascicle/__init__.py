"""fascicle: the fascicle (fibre) arrangement of a skeletal muscle from its 3D surface.

The muscle is filled with tetrahedra, Laplace's equation is solved between the two tendon
attachments (potential 1 on the origin, 0 on the insertion, no flux through the rest of the
surface), and streamlines of the gradient are traced: those are the fascicles.

    import fascicle
    result = fascicle.run("biceps-cut.stl", seeds=2000)
    print(result.metrics["length_mm"]["mean"])
    points = result.fascicles[0]           # (k, 3) float64, one fascicle
    result.write("out")                    # the files of `fascicle run -o out`

Options are typed keyword arguments named as the command line's flags (``cell_size=1.5`` for
``--cell-size 1.5``, ``no_tubes=True`` for ``--no-tubes``, a list for a repeatable flag);
``help(fascicle.run)`` lists them with their defaults, ``fascicle run --help`` explains them.
``None`` is the default (automatic) value, ``grading=False`` turns grading off. Errors raise
:class:`FascicleError` (a ``ValueError``) naming the keyword; Ctrl-C interrupts a long run with
``KeyboardInterrupt`` and writes nothing.
"""

from __future__ import annotations

import inspect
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
    "read_tracts",
    "compare",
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


Specs = Union[str, Sequence[str]]


def _plain(value: Any) -> Any:
    """A value json can write: numpy scalars and arrays as numbers and lists, paths as text."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise FascicleError(f"cannot pass {value!r} ({type(value).__name__}) as an option")


def _specs(value: Specs) -> List[str]:
    """Attachment specs as a list; ``"auto"`` is the empty list."""
    values = [value] if isinstance(value, str) else list(value)
    return [] if values == ["auto"] else values


def _options(function: Callable[..., Any], given: Dict[str, Any]) -> Dict[str, Any]:
    """The keyword arguments of ``function`` in ``given`` that differ from its defaults (what
    the library is told, and what report.json's command line shows)."""
    out: Dict[str, Any] = {}
    for name, parameter in inspect.signature(function).parameters.items():
        if parameter.kind is not inspect.Parameter.KEYWORD_ONLY or name not in given:
            continue
        if name in ("progress", "output", "force"):
            continue
        value = given[name]
        default = parameter.default
        if isinstance(value, tuple):
            value = list(value)
        if isinstance(default, tuple):
            default = list(default)
        if value is None or (type(value) is type(default) and value == default):
            continue
        out[name] = value
    return out


def _json(options: Dict[str, Any]) -> str:
    return json.dumps(options, default=_plain)


def _call(name: str, first: Optional[str], options: Dict[str, Any]) -> str:
    """``fascicle.run('scan.stl', seeds=2000)``: the call as report.json records it."""
    words = [first] if first is not None else []
    words += [f"{k}={v!r}" for k, v in options.items()]
    return f"fascicle.{name}({', '.join(words)})"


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

    def repair(
        self,
        *,
        cut: Specs = (),
        smooth: int = 0,
        components: str = "largest",
        no_fill: bool = False,
    ) -> "Surface":
        """The surface repaired as ``fascicle repair`` does (weld, drop bad triangles, orient
        outward, fill holes). ``cut``: half-space cuts such as ``"z<=240"`` (a list for
        several); ``smooth``: Taubin smoothing iterations; ``components``: which connected
        components to keep (``largest``, ``all``, ...); ``no_fill``: leave holes open. The
        repair report is the new surface's ``repair_report`` dict."""
        options = _options(Surface.repair, locals())
        native, report = self._native.repair(_json(options))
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
    ``biceps``, ``biceps-whole``, ``bipennate``, ``fan`` or ``curved-fan`` (see ``fascicle phantom --help``).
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


def run(
    surface: Union[Surface, PathLike],
    origin: Specs = "auto",
    insertion: Specs = "auto",
    *,
    proximal: Optional[str] = None,
    progress: Optional[Progress] = None,
    output: Optional[PathLike] = None,
    force: bool = False,
    scale: Optional[float] = None,
    no_repair: bool = False,
    cut: Specs = (),
    smooth: int = 0,
    components: str = "largest",
    no_fill: bool = False,
    cell_size: Optional[float] = None,
    resolution: Optional[int] = None,
    grading: Union[bool, str] = "on",
    min_cell_size: Optional[float] = None,
    cells_across: float = 2.5,
    refine: int = 0,
    mesher: str = "stuffing",
    solver: str = "amg",
    tolerance: float = 1e-10,
    bc: str = "auto",
    origin_potential: float = 1.0,
    insertion_potential: float = 0.0,
    conductivity: Specs = (),
    seeds: Optional[int] = None,
    grid: Optional[str] = None,
    seeding: Optional[str] = None,
    trace_tolerance: Optional[float] = None,
    max_length: Optional[float] = None,
    random_seed: int = 0,
    tube_radius: float = 0.5,
    tube_sides: int = 6,
    max_fibers: Optional[int] = None,
    fit: bool = False,
    fit_mode: str = "per-fascicle",
    view: Specs = (),
    size: Optional[str] = None,
    color_by: str = "potential",
    max_lines: int = 300,
    precision: str = "f32",
    compress: bool = False,
    binary: bool = False,
    pos_volume: bool = False,
    no_tubes: bool = False,
    no_render: bool = False,
    no_glb: bool = False,
    print: bool = False,
    outputs: Optional[Specs] = None,
    max_memory: Optional[str] = None,
    tendon: Optional[str] = None,
    tendon_fraction: Optional[float] = None,
) -> Result:
    """Runs the whole chain of ``fascicle run`` on a surface (a :class:`Surface` or a file
    path): repair, attach, mesh, solve, trace and measure. Returns a :class:`Result`.

    ``origin``/``insertion`` are attachment specs as on the command line (``"auto"``,
    ``"top"``, ``"group:NAME"``, ``"cut:1"``, ``"tip:2"``, ``"file:bone.stl"``, ...; a list
    for several regions). The other keywords are the flags of ``fascicle run --help`` (which
    explains each), with their defaults; ``None`` is automatic:

    - input and repair: ``scale`` (e.g. 1000 for metres), ``no_repair``, ``cut`` (``"z<=240"``
      or a list), ``smooth``, ``components``, ``no_fill``;
    - mesh: ``cell_size`` or ``resolution``, ``grading`` (``"on"``/``True``,
      ``"off"``/``False``), ``min_cell_size``, ``cells_across``, ``refine``, ``mesher``;
    - solve: ``solver``, ``tolerance``, ``bc``, ``origin_potential``, ``insertion_potential``,
      ``conductivity`` (``"GROUP=VALUE"`` or a list);
    - trace: ``seeds``, ``grid`` (``"20x30"``), ``seeding``, ``trace_tolerance``,
      ``max_length``, ``random_seed``;
    - outputs: ``tube_radius``, ``tube_sides``, ``max_fibers``, ``fit``, ``fit_mode``, ``view``,
      ``size`` (``"800x600"``), ``color_by``, ``max_lines``, ``precision``, ``compress``,
      ``binary``, ``pos_volume``, ``no_tubes``, ``no_render``, ``no_glb``, ``print``,
      ``outputs`` (names of the files to write), ``max_memory`` (``"8G"``);
    - tendon and belly: ``tendon`` (``"auto"``, the default, ``"off"``, or the tendon's
      regions ``"plane:z>=240,file:tendon.stl"``: half-spaces and insides of closed surfaces),
      ``tendon_fraction`` (the share of the belly's cross-section under which an end is
      thin, 0.1).

    ``progress(stage, done, total)`` is called from the calling thread as the work advances.
    With ``output``, the files of ``fascicle run -o OUTPUT`` are written too (``force=True`` to
    replace an existing folder). The work runs without the GIL; Ctrl-C raises
    ``KeyboardInterrupt`` and leaves nothing written. Errors raise :class:`FascicleError`
    naming the keyword (``seeds: expected a whole number ≥ 0, not -5``).
    """
    options = _options(run, locals())
    options.pop("origin", None)
    options.pop("insertion", None)
    native_surface = None
    path = None
    if isinstance(surface, Surface):
        native_surface = surface._native
        first = repr(surface)
    else:
        path = os.fspath(surface)
        first = repr(path)
    shown = {"origin": origin, "insertion": insertion}
    shown = {k: v for k, v in shown.items() if _specs(v)}
    call = _call("run", first, {**shown, **options})
    options["origin"] = _specs(origin)
    options["insertion"] = _specs(insertion)
    if output is not None and os.path.exists(output) and not force:
        raise FascicleError(
            f"{os.fspath(output)} already exists; use force=True to replace it (it is kept "
            "until the new results are complete)"
        )
    result = Result(_native.run(native_surface, path, _json(options), call, progress))
    if output is not None:
        result.write(output, force=force)
    return result


class Traced:
    """What :func:`trace` made: ``fascicles`` (:class:`Fascicles`), ``metrics`` (the metrics
    dict of report.json), ``report`` (the tracer's report: seeds, terminations, ...) and
    ``tendon`` (report.json's ``tendon``: what each end holds and why; ``None`` with
    ``tendon="off"``)."""

    def __init__(self, native: Any):
        self._native = native
        self.fascicles = Fascicles(native)
        self.metrics: Dict[str, Any] = json.loads(native.metrics_json())
        self.report: Dict[str, Any] = json.loads(native.report_json())
        self.tendon: Optional[Dict[str, Any]] = json.loads(native.tendon_json())

    def __repr__(self) -> str:
        return f"Traced({len(self.fascicles)} fascicles)"


def mesh(
    surface: Surface,
    origin: Specs = "auto",
    insertion: Specs = "auto",
    *,
    proximal: Optional[str] = None,
    progress: Optional[Progress] = None,
    cell_size: Optional[float] = None,
    resolution: Optional[int] = None,
    grading: Union[bool, str] = "on",
    min_cell_size: Optional[float] = None,
    cells_across: float = 2.5,
    refine: int = 0,
    mesher: str = "stuffing",
) -> Mesh:
    """Fills a closed surface with tetrahedra whose boundary faces are labelled origin,
    insertion or free, as ``fascicle mesh`` does (repair the surface first with
    :meth:`Surface.repair` if it has holes). The keywords are its flags: ``cell_size`` or
    ``resolution`` (cells along the longest extent; ``None`` chooses), ``grading``
    (``"on"``/``True`` or ``"off"``/``False``), ``min_cell_size``, ``cells_across``,
    ``refine`` (levels of 1-to-8 refinement) and ``mesher``.
    """
    options = _options(mesh, locals())
    options["origin"] = _specs(origin)
    options["insertion"] = _specs(insertion)
    return Mesh._wrap(_native.mesh(surface._native, _json(options), progress))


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


def solve(
    mesh: Mesh,
    *,
    progress: Optional[Progress] = None,
    solver: str = "amg",
    tolerance: float = 1e-10,
    bc: str = "auto",
    origin_potential: float = 1.0,
    insertion_potential: float = 0.0,
    conductivity: Specs = (),
) -> Field:
    """Solves Laplace's equation on a mesh: potential ``origin_potential`` on the origin,
    ``insertion_potential`` on the insertion, no flux through the free surface, as ``fascicle
    solve`` does. ``solver`` (``amg``, ``cg``, ``jacobi``, ``cholesky``), ``tolerance`` (the
    relative residual of the iterative solvers), ``bc`` (``auto``, ``dirichlet`` or ``flux``) and
    ``conductivity`` (``"GROUP=VALUE"`` or a list) are its flags."""
    options = _options(solve, locals())
    return Field(_native.solve(mesh._native, _json(options), progress))


def trace(
    field: Field,
    *,
    progress: Optional[Progress] = None,
    seeds: Optional[int] = None,
    grid: Optional[str] = None,
    seeding: Optional[str] = None,
    tolerance: Optional[float] = None,
    max_length: Optional[float] = None,
    random_seed: int = 0,
    tendon: Optional[str] = None,
    tendon_fraction: Optional[float] = None,
) -> Traced:
    """Traces the fascicles of a solved field from the origin to the insertion and measures
    them, as ``fascicle trace`` does: ``seeds`` (how many), ``grid`` (``"20x30"``: the paper's
    grid seeding), ``seeding`` (``area``, ``flux``, ``grid``, ``volume``), ``tolerance`` (the
    local error of a step, mm), ``max_length`` (mm) and ``random_seed``; ``None`` is
    automatic. ``tendon`` and ``tendon_fraction`` tell tendon from belly as :func:`run` does
    (``"auto"``, the default, ``"off"``, or the tendon's regions): the metrics then hold the
    muscle lengths and :attr:`Traced.tendon` what each end holds."""
    options = _options(trace, locals())
    if "tolerance" in options:
        options["trace_tolerance"] = options.pop("tolerance")
    return Traced(_native.trace(field._native, _json(options), progress))


def read_tracts(path: PathLike) -> List[np.ndarray]:
    """Reads DTI fibre tracts (MRtrix ``.tck``, TrackVis ``.trk`` in world mm as nibabel
    gives them, MATLAB ``.mat`` with ``tracts_xyz`` and ``fibindex``, VTK ``.vtk``/``.vtp``
    polylines): one ``(k, 3)`` float64 array per tract."""
    points, ends = _native.read_tracts(os.fspath(path))
    xyz = _floats(points, 3)
    stops = _ints(ends)
    starts = np.concatenate([[0], stops[:-1]]).astype(np.int64)
    return [xyz[a:b] for a, b in zip(starts, stops)]


def compare(
    source: Union["Result", Field, PathLike],
    tracts: Union[PathLike, Sequence[np.ndarray]],
    *,
    min_tract_length: float = 10.0,
    max_tract_turn: float = 6.0,
    dti_convention: Optional[str] = None,
    dti_frame: Optional[str] = None,
    min_fa: float = 0.0,
) -> Dict[str, Any]:
    """Scores a fibre field against measured tracts, or a DTI volume voxel by voxel, as
    ``fascicle compare`` does.

    ``source`` is a :class:`Result` (its fascicles' lengths are compared too), a
    :class:`Field`, a run folder or a ``field.vtu``; ``tracts`` a tract file or a list of
    ``(k, 3)`` arrays in the muscle's frame (mm). Tracts shorter than ``min_tract_length``
    (mm) or turning more than ``max_tract_turn`` (degrees per mm) are left out.

    Returns compare.json's content (``field`` and ``long_axis`` angle summaries, ``regions``,
    ``length_mm``, ``pennation_deg``, ...) with ``scores``: per scored tract point its
    ``tract`` and ``point`` numbers, ``position`` ``(n, 3)``, ``inside``, ``field_deg``,
    ``long_axis_deg`` and ``depth_mm`` (NaN outside the mesh).

    When ``tracts`` is a NIfTI file (``.nii``, ``.nii.gz``: tensors, principal eigenvectors
    or matrices), its voxels are scored instead: ``dti_convention`` (``"fsl"``,
    ``"mrtrix"``, ``"dipy"``) names the tool that wrote it (its tensor order and vector
    frame; without it a tensor's order is found from the data, and a vector map needs it),
    ``dti_frame`` (``"world"``, ``"voxel"``, ``"fsl-voxel"``) overrides the frame, and voxels
    with a lower fractional anisotropy than ``min_fa`` are left out. Then ``scores`` holds
    per voxel inside the mesh its ``index`` ``(n, 3)``, ``fa``, ``position``, ``field_deg``,
    ``long_axis_deg`` and ``depth_mm``."""
    native = getattr(source, "_native", None)
    if native is None:
        native = os.fspath(source)
    if isinstance(tracts, (str, os.PathLike)) and _native.is_dti_volume(os.fspath(tracts)):
        text, rows = _native.compare_volume(
            native, os.fspath(tracts), dti_convention, dti_frame, float(min_fa)
        )
        volume: Dict[str, Any] = json.loads(text)
        table = _floats(rows, 10)
        volume["scores"] = {
            "index": table[:, 0:3].astype(np.int64),
            "fa": table[:, 3],
            "position": table[:, 4:7],
            "field_deg": table[:, 7],
            "long_axis_deg": table[:, 8],
            "depth_mm": table[:, 9],
        }
        return volume
    if isinstance(tracts, (str, os.PathLike)):
        lines = read_tracts(tracts)
    else:
        lines = [np.asarray(t, dtype=np.float64).reshape(-1, 3) for t in tracts]
    if not lines:
        raise FascicleError("compare: no tracts given")
    points = np.ascontiguousarray(np.concatenate(lines), dtype="<f8")
    ends = np.cumsum([len(t) for t in lines]).astype("<i8")
    text, rows = _native.compare(
        native, points.tobytes(), ends.tobytes(), float(min_tract_length), float(max_tract_turn)
    )
    result: Dict[str, Any] = json.loads(text)
    table = _floats(rows, 9)
    result["scores"] = {
        "tract": table[:, 0].astype(np.int64),
        "point": table[:, 1].astype(np.int64),
        "position": table[:, 2:5],
        "inside": table[:, 5] > 0.5,
        "field_deg": table[:, 6],
        "long_axis_deg": table[:, 7],
        "depth_mm": table[:, 8],
    }
    return result
