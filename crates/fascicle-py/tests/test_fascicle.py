"""pytest suite of the Python package, run on the installed wheel (see .ci/run)."""

import _thread
import json
import os
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import fascicle

REPO = Path(__file__).resolve().parents[3]


def cli():
    """The fascicle binary of this checkout (or on PATH); None when there is none."""
    for candidate in [os.environ.get("FASCICLE_BIN"), REPO / "target/release/fascicle"]:
        if candidate and Path(candidate).is_file():
            return str(candidate)
    return shutil.which("fascicle")


def untimed(value):
    """A report without its wall-clock times."""
    if isinstance(value, dict):
        return {
            k: untimed(v)
            for k, v in value.items()
            if not (k.endswith("seconds") or k == "timings_s")
        }
    if isinstance(value, list):
        return [untimed(v) for v in value]
    return value


def test_the_cylinders_fascicles_are_straight_and_as_long_as_the_cylinder():
    result = fascicle.run(fascicle.phantom("cylinder"), seeds=200)
    f = result.fascicles
    assert len(f) == 200
    assert all(t == "reached_insertion" for t in f.terminations)
    # Radius 20, length 100 along z: every fascicle an axial line 100 mm long.
    assert np.abs(f.lengths - 100.0).max() < 1e-3
    for line in f:
        drift = np.linalg.norm(line[:, :2] - line[0, :2], axis=1).max()
        assert drift < 0.02
        assert line[0, 2] == pytest.approx(100.0, abs=1e-6)
        assert line[-1, 2] == pytest.approx(0.0, abs=1e-6)
    # The potential is linear in z.
    u = result.potential
    z = result.mesh.nodes[:, 2]
    assert np.abs(u - z / 100.0).max() < 1e-4


def test_arrays_have_the_documented_shapes_and_dtypes():
    result = fascicle.run(fascicle.phantom("spindle"), seeds=50, no_tubes=True)
    m = result.mesh
    n, k = len(m.nodes), len(m.tets)
    assert m.nodes.shape == (n, 3) and m.nodes.dtype == np.float64
    assert m.tets.shape == (k, 4) and m.tets.dtype == np.int64
    assert m.tets.min() >= 0 and m.tets.max() < n
    assert m.boundary_faces.shape[1] == 3 and m.boundary_faces.dtype == np.int64
    assert m.boundary_labels.shape == (len(m.boundary_faces),)
    assert set(np.unique(m.boundary_labels)) == {0, 1, 2}
    assert result.potential.shape == (n,) and result.potential.dtype == np.float64
    assert result.gradient.shape == (n, 3)
    assert result.cell_gradient.shape == (k, 3)
    assert result.fiber.shape == (k, 3)
    assert np.allclose(np.linalg.norm(result.fiber, axis=1), 1.0)
    assert 0.0 <= result.potential.min() and result.potential.max() <= 1.0
    f = result.fascicles
    assert f.points.dtype == np.float64 and f.points.shape[1] == 3
    assert f.offsets[0] == 0 and f.offsets[-1] == len(f.points)
    assert f.potential.shape == f.arc_length.shape == (len(f.points),)
    assert len(f.lines) == len(f) == result.metrics["seeded"] == 50
    assert result.report["mesh"]["tets"] == k
    # The fascicles start on the origin (potential 1) and descend.
    assert all(line_u[0] > line_u[-1] for line_u in np.split(f.potential, f.offsets[1:-1]))


def test_a_surface_from_arrays_runs_and_keeps_its_groups():
    p = fascicle.phantom("cylinder", resolution=10)
    s = fascicle.Surface(p.vertices, p.faces, groups=p.groups)
    assert np.array_equal(s.vertices, p.vertices) and np.array_equal(s.faces, p.faces)
    assert set(s.groups) == {"surface", "origin", "insertion"}
    for name, faces in p.groups.items():
        assert np.array_equal(s.groups[name], faces)
    info = s.inspect()
    assert info["watertight"] and info["triangles"] == len(p.faces)
    result = fascicle.run(s, origin="group:origin", insertion="group:insertion", seeds=20)
    assert result.metrics["reached_insertion"] == 20
    repaired = s.repair()
    assert repaired.inspect()["watertight"]
    assert "holes_filled" in json.dumps(repaired.repair_report)


@pytest.mark.skipif(cli() is None, reason="no fascicle binary: build it with cargo build --release")
def test_run_matches_the_command_lines_report_exactly(tmp_path):
    out = tmp_path / "cli"
    subprocess.run(
        [cli(), "run", "--phantom", "biceps", "--seeds", "300", "-o", str(out), "-q"],
        check=True,
    )
    with open(out / "report.json") as f:
        cli_report = json.load(f)
    result = fascicle.run(fascicle.phantom("biceps"), seeds=300)
    assert result.metrics == cli_report["fascicles"]
    for key in ["surface", "mesh", "solve", "trace", "attach"]:
        assert untimed(result.report[key]) == untimed(cli_report[key]), key
    # The files it writes are the command line's, byte for byte (report.json aside).
    mine = tmp_path / "py"
    report = result.write(mine)
    assert report["outputs"] == cli_report["outputs"]
    for name in ["fascicles.csv", "streamlines.geo", "mesh.msh"]:
        assert (mine / name).read_bytes() == (out / name).read_bytes(), name


def test_bad_input_raises_fascicle_error_with_the_command_lines_message(tmp_path):
    assert issubclass(fascicle.FascicleError, ValueError)
    p = fascicle.phantom("cylinder", resolution=8)
    v = p.vertices.copy()
    v[3, 1] = np.nan
    with pytest.raises(fascicle.FascicleError, match="non-finite"):
        fascicle.Surface(v, p.faces)
    bad = p.faces.copy()
    bad[0, 0] = len(v) + 5
    with pytest.raises(fascicle.FascicleError, match="refers to vertex"):
        fascicle.Surface(p.vertices, bad)
    # Options are Python's own keyword parameters: a misspelt one is Python's TypeError.
    with pytest.raises(TypeError, match="no_such_option"):
        fascicle.run(p, no_such_option=3)
    # An attachment that selects nothing: the CLI's message, word for word.
    stl = tmp_path / "c.stl"
    with pytest.raises(fascicle.FascicleError) as raised:
        fascicle.run(p, origin="group:nothing")
    message = str(raised.value)
    assert "nothing" in message
    if cli() is not None:
        obj = tmp_path / "c.obj"
        subprocess.run([cli(), "phantom", "cylinder", "--resolution", "8", "-o", str(obj), "-q"], check=True)
        done = subprocess.run(
            [cli(), "run", str(obj), "--origin", "group:nothing", "-o", str(tmp_path / "o")],
            capture_output=True,
            text=True,
        )
        assert done.returncode != 0
        subprocess_message = done.stderr.strip().splitlines()[-1]
        with pytest.raises(fascicle.FascicleError) as from_file:
            fascicle.run(obj, origin="group:nothing")
        assert subprocess_message == "error: " + str(from_file.value)
        # A message that names an option names it as the caller wrote it: the keyword here,
        # the flag on the command line; otherwise the same words.
        done = subprocess.run(
            [cli(), "run", str(obj), "--seeds", "0", "-o", str(tmp_path / "o")],
            capture_output=True,
            text=True,
        )
        with pytest.raises(fascicle.FascicleError) as bad_option:
            fascicle.run(obj, seeds=0)
        assert str(bad_option.value) == "seeds must ask for at least 1 fascicle"
        assert done.stderr.strip().splitlines()[-1] == "error: --seeds must ask for at least 1 fascicle"
    # An unreadable file.
    stl.write_bytes(b"\x00garbage" * 3)
    with pytest.raises(fascicle.FascicleError):
        fascicle.read_surface(stl)


def test_keyboard_interrupt_stops_a_run_and_leaves_no_output(tmp_path):
    out = tmp_path / "out"
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # Large enough to take several seconds (about 2.8 s), so the interrupt lands in
            # the work and not after the folder is written.
            fascicle.run(fascicle.phantom("biceps"), resolution=200, output=out)
    finally:
        timer.cancel()
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_two_runs_in_threads_give_identical_results():
    surface = fascicle.phantom("fan", resolution=10)
    results = [None, None]

    def work(i):
        results[i] = fascicle.run(surface, seeds=100, no_tubes=True)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    a, b = results
    assert np.array_equal(a.fascicles.points, b.fascicles.points)
    assert np.array_equal(a.potential, b.potential)
    assert a.metrics == b.metrics


def test_progress_reports_the_stages_from_the_calling_thread():
    calls = []
    me = threading.get_ident()
    fascicle.run(
        fascicle.phantom("spindle", resolution=10),
        seeds=30,
        progress=lambda stage, done, total: calls.append((stage, done, total, threading.get_ident())),
    )
    stages = {c[0] for c in calls}
    assert stages, "no progress reported"
    assert all(c[3] == me for c in calls)
    assert all(c[1] >= 0 and c[2] >= 0 for c in calls)


def test_an_error_in_the_progress_callback_stops_the_run():
    def boom(stage, done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        fascicle.run(fascicle.phantom("biceps"), progress=boom)


def test_to_meshio_where_installed(tmp_path):
    meshio = pytest.importorskip("meshio")
    result = fascicle.run(fascicle.phantom("spindle", resolution=10), seeds=10)
    m = result.to_meshio()
    path = tmp_path / "m.vtu"
    m.write(path)
    back = meshio.read(path)
    assert len(back.points) == len(result.mesh.nodes)
    assert np.allclose(back.point_data["potential"], result.potential)


def test_the_stages_one_by_one_give_what_run_gives():
    surface = fascicle.phantom("spindle", resolution=12)
    # The stages have no tendon step: compare with a run without it.
    whole = fascicle.run(surface, seeds=60, tendon="off")
    m = fascicle.mesh(surface, resolution=whole.report["parameters"]["mesh"]["resolution"])
    assert np.array_equal(m.nodes, whole.mesh.nodes)
    assert np.array_equal(m.tets, whole.mesh.tets)
    assert m.report["tets"] == len(m.tets)
    field = fascicle.solve(m)
    assert np.array_equal(field.potential, whole.potential)
    assert field.report["iterations"] > 0
    traced = fascicle.trace(field, seeds=60, tendon="off")
    assert np.array_equal(traced.fascicles.points, whole.fascicles.points)
    assert traced.metrics == whole.metrics
    assert traced.report["seeds"] == 60
    assert traced.tendon is None


def test_trace_tells_tendon_from_belly_as_run_does():
    surface = fascicle.phantom("biceps-whole", resolution=12)
    whole = fascicle.run(surface, seeds=60)
    m = fascicle.mesh(surface, resolution=whole.report["parameters"]["mesh"]["resolution"])
    traced = fascicle.trace(fascicle.solve(m), seeds=60)
    assert traced.metrics == whole.metrics
    assert traced.tendon == whole.report["tendon"]
    assert traced.tendon["origin"]["tendon"] and traced.tendon["insertion"]["tendon"]
    muscle, total = traced.metrics["muscle_length_mm"]["mean"], traced.metrics["length_mm"]["mean"]
    assert total - 70 < muscle < total - 50
    # A given tendon that holds no tet is a warning of the trace, every tet muscle.
    nowhere = fascicle.trace(fascicle.solve(m), seeds=10, tendon="plane:z>=10000")
    assert any("no tet of the muscle lies in the tendon" in w for w in nowhere.report["warnings"])
    assert nowhere.tendon["tendon_tets"] == 0
    with pytest.raises(fascicle.FascicleError, match="tendon_fraction"):
        fascicle.trace(fascicle.solve(m), seeds=10, tendon="off", tendon_fraction=0.2)


def test_a_mesh_of_your_own_solves_to_the_same_field(tmp_path):
    whole = fascicle.run(fascicle.phantom("cylinder", resolution=10), seeds=20)
    m = whole.mesh
    labels = m.boundary_labels
    # Tets flipped to negative orientation and attachment faces reversed and shuffled: the
    # library orients and matches them.
    rng = np.random.default_rng(3)
    origin = m.boundary_faces[labels == 1][:, ::-1]
    own = fascicle.Mesh(
        m.nodes,
        m.tets[:, [0, 1, 3, 2]],
        rng.permutation(origin),
        m.boundary_faces[labels == 2],
    )
    assert own.report is None
    assert np.array_equal(np.sort(own.tets, axis=1), np.sort(m.tets, axis=1))
    assert (own.boundary_labels == 1).sum() == (labels == 1).sum()
    field = fascicle.solve(own)
    assert np.abs(field.potential - whole.potential).max() < 1e-9
    traced = fascicle.trace(field, seeds=20)
    assert np.abs(traced.fascicles.lengths - 100.0).max() < 1e-3
    # A face that is not on the boundary, a node out of range: clear errors.
    with pytest.raises(fascicle.FascicleError, match="not boundary faces"):
        fascicle.Mesh(m.nodes, m.tets, m.tets[:1, :3], m.boundary_faces[labels == 2])
    with pytest.raises(fascicle.FascicleError, match="refers to node"):
        fascicle.Mesh(m.nodes, m.tets + len(m.nodes), origin, origin)
    # The mesh.msh a run writes reads back with its attachments.
    whole.write(tmp_path / "out")
    back = fascicle.read_mesh(tmp_path / "out" / "mesh.msh")
    assert len(back.tets) == len(m.tets)
    assert (back.boundary_labels == 1).sum() == (labels == 1).sum()
    assert np.abs(fascicle.solve(back).potential - whole.potential).max() < 1e-6


def test_to_pyvista_where_installed():
    pytest.importorskip("pyvista")
    result = fascicle.run(fascicle.phantom("spindle", resolution=10), seeds=10)
    grid, lines = result.to_pyvista()
    assert grid.n_cells == len(result.mesh.tets) and grid.n_points == len(result.mesh.nodes)
    assert np.array_equal(grid.point_data["potential"], result.potential)
    assert lines.n_lines == len(result.fascicles)
    assert lines.n_points == len(result.fascicles.points)


def test_keywords_are_typed_values_with_the_command_lines_defaults():
    import inspect

    defaults = json.loads(fascicle._native.run_defaults())
    parameters = inspect.signature(fascicle.run).parameters
    for name, value in defaults.items():
        assert name in parameters, name
        default = parameters[name].default
        if name in ("origin", "insertion"):
            assert default == "auto"
        elif isinstance(value, list):
            assert list(default) == value, name
        else:
            assert default == value, (name, default, value)
    assert "seeds" in fascicle.run.__doc__ and "cell_size" in fascicle.run.__doc__
    # The stages one by one and the repair repeat run's keywords: the same defaults (their
    # names are the settings' fields, but trace's step tolerance, `tolerance`, is run's
    # `trace_tolerance`).
    stage_functions = [fascicle.mesh, fascicle.solve, fascicle.trace, fascicle.Surface.repair]
    checked = 0
    for function in stage_functions:
        for name, p in inspect.signature(function).parameters.items():
            if p.kind is not inspect.Parameter.KEYWORD_ONLY or name == "progress":
                continue
            run_name = "trace_tolerance" if function is fascicle.trace and name == "tolerance" else name
            assert run_name in defaults, (function.__name__, name)
            assert p.default == parameters[run_name].default, (function.__name__, name)
            checked += 1
    assert checked == 8 + 6 + 8 + 4, checked


def test_negative_false_and_bad_values_mean_what_they_say():
    cylinder = fascicle.phantom("cylinder", resolution=10)
    default = fascicle.run(cylinder, seeds=30, no_tubes=True, no_render=True)
    # An origin below the insertion: the same fascicles, the field's own potentials.
    flipped = fascicle.run(
        cylinder, seeds=30, origin_potential=-1, insertion_potential=1, no_tubes=True,
        no_render=True,
    )
    assert np.abs(flipped.fascicles.points - default.fascicles.points).max() < 1e-6
    assert np.abs(flipped.potential - (1 - 2 * default.potential)).max() < 1e-9
    assert np.abs(flipped.fiber - default.fiber).max() < 1e-6  # the solver stops at 1e-10
    # grading=False is the uniform lattice, as grading="off".
    off = fascicle.mesh(cylinder, grading="off")
    assert len(fascicle.mesh(cylinder, grading=False).tets) == len(off.tets)
    assert len(fascicle.mesh(cylinder).tets) != len(off.tets)
    # A value of the wrong kind names its keyword.
    with pytest.raises(fascicle.FascicleError, match="^seeds: expected a whole number"):
        fascicle.run(cylinder, seeds=-5)
    with pytest.raises(fascicle.FascicleError, match="^trace_tolerance must be a positive length"):
        fascicle.run(cylinder, trace_tolerance=-1)
    with pytest.raises(fascicle.FascicleError, match="^solver: .*amg"):
        fascicle.solve(fascicle.mesh(cylinder), solver="fastest")
    # report.json's command line is the Python call (keywords in the signature's order).
    line = flipped.report["input"]["command_line"]
    assert line == [
        f"fascicle.run({cylinder!r}, origin_potential=-1, insertion_potential=1, seeds=30, "
        "no_tubes=True, no_render=True)"
    ]


def _tracts_along(result, tilt_deg, count=12):
    """Straight tracts through the middle of the cylinder phantom, tilted from its axis (z)
    by `tilt_deg` about x, 1-mm steps."""
    nodes = result.mesh.nodes
    low, high = nodes.min(axis=0), nodes.max(axis=0)
    centre = 0.5 * (low + high)
    radius = 0.25 * (high[0] - low[0])
    t = np.radians(tilt_deg)
    d = np.array([0.0, np.sin(t), np.cos(t)])
    length = 0.5 * (high[2] - low[2])
    lines = []
    for k in range(count):
        a = 2 * np.pi * k / count
        start = centre + radius * np.array([np.cos(a), np.sin(a), 0.0]) - 0.5 * length * d
        steps = np.arange(0.0, length, 1.0)
        lines.append(start + steps[:, None] * d)
    return lines


def test_compare_scores_tracts_along_the_field_at_zero_and_tilted_ones_at_their_tilt():
    result = fascicle.run(fascicle.phantom("cylinder"), seeds=200, no_tubes=True)
    exact = fascicle.compare(result, _tracts_along(result, 0.0))
    assert exact["inside_share"] == 1.0
    assert exact["field"]["mean_deg"] < 1e-6
    assert exact["long_axis"]["mean_deg"] < 1e-6
    tilted = fascicle.compare(result, _tracts_along(result, 15.0))
    assert abs(tilted["field"]["mean_deg"] - 15.0) < 1e-6
    assert tilted["field"]["within_20"] == 1.0 and tilted["field"]["within_10"] == 0.0
    scores = tilted["scores"]
    assert scores["position"].shape == (tilted["points"], 3)
    assert np.all(np.abs(scores["field_deg"] - 15.0) < 1e-6)
    # The fascicles (the run's) run the cylinder's length.
    height = np.ptp(result.mesh.nodes[:, 2])
    assert abs(tilted["length_mm"]["fascicles"]["mean"] - height) < 1e-6 * height


def test_compare_refuses_tracts_in_another_frame():
    result = fascicle.run(fascicle.phantom("cylinder"), seeds=50, no_tubes=True)
    far = [t + 1000.0 for t in _tracts_along(result, 0.0)]
    with pytest.raises(fascicle.FascicleError, match="another frame"):
        fascicle.compare(result, far)


def test_a_trk_with_an_oblique_affine_reads_as_nibabel_reads_it(tmp_path):
    nib = pytest.importorskip("nibabel")
    rng = np.random.default_rng(7)
    # An oblique affine: rotated 20 degrees about z and 10 about x, anisotropic voxels,
    # an offset origin.
    rz, rx = np.radians(20.0), np.radians(10.0)
    rot_z = np.array([[np.cos(rz), -np.sin(rz), 0], [np.sin(rz), np.cos(rz), 0], [0, 0, 1]])
    rot_x = np.array([[1, 0, 0], [0, np.cos(rx), -np.sin(rx)], [0, np.sin(rx), np.cos(rx)]])
    affine = np.eye(4)
    affine[:3, :3] = rot_z @ rot_x @ np.diag([1.5, 1.2, 4.0])
    affine[:3, 3] = [-39.0, 12.5, -7.25]
    lines = [rng.uniform(-20, 40, size=(int(rng.integers(5, 30)), 3)) for _ in range(25)]
    header = {
        nib.streamlines.Field.VOXEL_TO_RASMM: affine,
        nib.streamlines.Field.VOXEL_SIZES: (1.5, 1.2, 4.0),
        nib.streamlines.Field.DIMENSIONS: (60, 70, 30),
    }
    tractogram = nib.streamlines.Tractogram(lines, affine_to_rasmm=np.eye(4))
    path = tmp_path / "oblique.trk"
    nib.streamlines.save(tractogram, str(path), header=header)
    want = list(nib.streamlines.load(str(path)).streamlines)
    got = fascicle.read_tracts(path)
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.shape == w.shape
        assert np.max(np.abs(g - w)) < 1e-4


def _dti_along_z(nib, nodes, linear, convention, path):
    """A tensor volume written by nibabel of the cylinder phantom's field (fibres along z),
    2 mm voxels placed by the sform `linear`, in `convention`'s component order and frame."""
    low, high = nodes.min(axis=0), nodes.max(axis=0)
    n = int(np.ceil(np.linalg.norm(high - low) / 2.0)) + 4
    affine = np.eye(4)
    affine[:3, :3] = linear
    affine[:3, 3] = 0.5 * (low + high) - linear @ np.full(3, 0.5 * (n - 1))
    axes = linear / np.linalg.norm(linear, axis=0)
    d = np.linalg.solve(axes, [0.0, 0.0, 1.0])  # along the voxel axes
    if convention == "mrtrix":
        d = np.array([0.0, 0.0, 1.0])  # world
    elif convention == "fsl" and np.linalg.det(linear) > 0:
        d[0] = -d[0]  # FSL's radiological voxel frame
    t = 0.4e-3 * np.eye(3) + 1.2e-3 * np.outer(d, d)
    order = {
        "fsl": [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)],
        "mrtrix": [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)],
        "dipy": [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)],
    }[convention]
    data = np.broadcast_to(np.array([t[a, b] for a, b in order], dtype=np.float32), (n, n, n, 6))
    image = nib.Nifti1Image(np.ascontiguousarray(data), affine)
    nib.save(image, str(path))
    return image


@pytest.mark.parametrize("convention", ["fsl", "mrtrix", "dipy"])
def test_a_nifti_tensor_volume_written_by_nibabel_compares_at_zero(tmp_path, convention):
    nib = pytest.importorskip("nibabel")
    result = fascicle.run(fascicle.phantom("cylinder"), seeds=20, no_tubes=True, no_render=True)
    turn = np.radians(30.0)
    rot_y = np.array([[np.cos(turn), 0, np.sin(turn)], [0, 1, 0], [-np.sin(turn), 0, np.cos(turn)]])
    # An oblique sform with i flipped (det < 0), and one without (det > 0: FSL negates i).
    for flip in (-1.0, 1.0):
        path = tmp_path / f"tensor_{convention}_{flip:+.0f}.nii.gz"
        _dti_along_z(nib, result.mesh.nodes, rot_y @ np.diag([2.0 * flip, 2.0, 2.0]), convention, path)
        c = fascicle.compare(result, path, dti_convention=convention)
        assert c["measured"] == "dti volume"
        assert c["volume"]["order"] == {"dipy": "lower-triangular"}.get(convention, convention)
        assert c["field"]["p90_deg"] < 1e-3, (convention, flip, c["field"])
        assert c["inside"] > 100 and c["muscle_in_view_share"] == 1.0
        scores = c["scores"]
        assert scores["index"].shape == (c["inside"], 3)
        assert np.all(scores["field_deg"] < 1e-3)
        # The frame matters: read as world coordinates, the voxel-frame tensors are 30 off.
        if convention != "mrtrix":
            wrong = fascicle.compare(result, path, dti_convention=convention, dti_frame="world")
            assert abs(wrong["field"]["mean_deg"] - 30.0) < 1e-3


def test_a_nifti_with_a_singular_affine_is_refused(tmp_path):
    nib = pytest.importorskip("nibabel")
    result = fascicle.run(fascicle.phantom("cylinder"), seeds=20, no_tubes=True, no_render=True)
    path = tmp_path / "singular.nii"
    image = _dti_along_z(nib, result.mesh.nodes, np.diag([2.0, 2.0, 2.0]), "fsl", path)
    singular = np.diag([2.0, 0.0, 2.0, 1.0])
    image.header.set_sform(singular, code=2)
    image.header.set_qform(None, code=0)
    nib.save(nib.Nifti1Image(np.asanyarray(image.dataobj), None, image.header), str(path))
    assert nib.load(str(path)).header["sform_code"] == 2
    with pytest.raises(fascicle.FascicleError, match="singular"):
        fascicle.compare(result, path, dti_convention="fsl")
