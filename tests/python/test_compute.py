"""meshsal.read_mesh / write_mesh / compute against the executables."""
import threading
import time

import numpy as np
import pytest

import meshsal
from conftest import BUNNY, run_tool


def test_read_mesh_gives_the_files_vertices_and_triangles(bunny):
    V, F = bunny
    assert V.dtype == np.float64 and V.shape == (8000, 3)
    assert F.dtype == np.int32 and F.ndim == 2 and F.shape[1] == 3
    assert F.min() == 0 and F.max() == 7999
    first = [float(x) for x in next(l for l in open(BUNNY) if l.startswith("v ")).split()[1:4]]
    np.testing.assert_array_equal(V[0], np.float32(first))  # coordinates at float precision


def test_compute_equals_the_executables_txt(py_default, tool):
    s = py_default
    assert s.dtype == np.float64 and s.shape == (8000,)
    assert s.min() >= 0.0 and s.max() <= 1.0
    np.testing.assert_allclose(s, tool["map"], rtol=0, atol=1e-6)


def test_compute_takes_the_executables_options(bunny, tmp_path):
    out = tmp_path / "paper.txt"
    run_tool("meshsal", BUNNY, out, "--preset", "paper", "--segments", "20", "--sigma2", "0.1")
    s = meshsal.compute(*bunny, preset="paper", segments=20, sigma2=0.1)
    np.testing.assert_allclose(s, np.loadtxt(out), rtol=0, atol=1e-6)


def test_compute_runs_the_baselines_and_reads_files(bunny, tmp_path):
    out = tmp_path / "curvature.txt"
    run_tool("meshsal", BUNNY, out, "--method", "curvature")
    s = meshsal.compute(*bunny, method="curvature")
    np.testing.assert_allclose(s, np.loadtxt(out), rtol=0, atol=1e-6)
    np.testing.assert_array_equal(meshsal.compute(str(BUNNY), method="curvature"), s)


def test_write_mesh_round_trips_every_format(bunny, tmp_path):
    V, F = bunny
    for ext in ("obj", "off", "ply", "om"):
        path = tmp_path / f"bunny.{ext}"
        meshsal.write_mesh(path, V, F)
        V2, F2 = meshsal.read_mesh(path)
        np.testing.assert_array_equal(V2, V)
        np.testing.assert_array_equal(F2, F)


def test_write_mesh_stores_vertex_arrays_in_om(bunny, tmp_path):
    V, F = bunny
    ids = np.arange(len(V)) % 7
    value = np.linspace(0, 1, len(V))
    rows = np.tile(np.arange(4, dtype=np.float32), (len(V), 1))
    meshsal.write_mesh(tmp_path / "a.om", V, F, ids=ids, value=value, rows=rows)
    m = meshsal.Mesh.load(tmp_path / "a.om")
    np.testing.assert_array_equal(m.values("meshsal.ids"), ids)  # (the meshsal. prefix added)
    np.testing.assert_allclose(m.values("meshsal.value"), value.astype(np.float32))
    assert m.property("meshsal.rows").shape == (m.n_vertices, 4)
    meshsal.write_mesh(tmp_path / "b.om", V, F, **{"meshsal.saliency": value})
    assert meshsal.Mesh.load(tmp_path / "b.om").property("meshsal.saliency").dtype == np.float32
    with pytest.raises(meshsal.OptionError):
        meshsal.write_mesh(tmp_path / "a.obj", V, F, value=value)
    meshsal.write_mesh(tmp_path / "a.ply", V, F, saliency=value)  # quality + colours
    assert meshsal.read_mesh(tmp_path / "a.ply")[0].shape == V.shape


def test_progress_reaches_the_callback_with_the_gil_released(bunny):
    calls, seen = [], []
    mesh = meshsal.Mesh(*bunny)
    t = threading.Thread(target=lambda: mesh.describe(threads=1, progress=lambda label, f: calls.append((label, f))))
    t.start()
    while t.is_alive():  # this thread runs during the stage only if the stage released the GIL
        seen.append(len(calls))
        time.sleep(0.0005)
    t.join()
    assert calls and calls[-1] == ("describe", 1.0)
    fractions = [f for _, f in calls]
    assert fractions == sorted(fractions) and len(fractions) >= 5
    assert any(0 < n < len(calls) for n in seen)  # seen between the first and the last report


def test_an_exception_in_the_callback_is_raised_after_the_stage(bunny):
    def bad(label, fraction):
        raise RuntimeError("stop here")

    mesh = meshsal.Mesh(*bunny)
    with pytest.raises(RuntimeError, match="stop here"):
        mesh.describe(progress=bad)
    assert mesh.property("meshsal.zernike").shape == (8000, 25)  # the stage itself finished
    with pytest.raises(TypeError):
        meshsal.compute(*bunny, progress=3)
