"""Bad input raises the documented exception (docs/python.md, "Errors")."""
import numpy as np
import pytest

import meshsal

TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int32)


def test_the_hierarchy():
    assert issubclass(meshsal.InputError, meshsal.Error) and issubclass(meshsal.InputError, ValueError)
    assert issubclass(meshsal.MissingPropertyError, meshsal.InputError)
    assert issubclass(meshsal.OptionError, meshsal.Error) and issubclass(meshsal.OptionError, ValueError)
    assert issubclass(meshsal.IOError, meshsal.Error) and issubclass(meshsal.IOError, OSError)
    assert issubclass(meshsal.SolverError, meshsal.Error) and issubclass(meshsal.SolverError, RuntimeError)


def test_nan_and_huge_coordinates():
    V = TETRA_V.copy()
    V[2, 1] = np.nan
    with pytest.raises(meshsal.InputError, match=r"V\[2\] has a non-finite coordinate"):
        meshsal.Mesh(V, TETRA_F)
    V[2, 1] = 1e300
    with pytest.raises(meshsal.InputError, match="float range"):
        meshsal.compute(V, TETRA_F)


def test_face_indices_out_of_range():
    for bad in (4, -1):
        F = TETRA_F.copy()
        F[1, 2] = bad
        with pytest.raises(meshsal.InputError, match=rf"F\[1\] has vertex index {bad}, V has 4 vertices"):
            meshsal.Mesh(TETRA_V, F)


def test_wrong_shapes():
    with pytest.raises(meshsal.InputError, match=r"V must have shape \(n, 3\), not \(4, 2\)"):
        meshsal.Mesh(TETRA_V[:, :2], TETRA_F)
    with pytest.raises(meshsal.InputError, match="F must have shape"):
        meshsal.Mesh(TETRA_V, TETRA_F.ravel())
    with pytest.raises(meshsal.InputError, match="F has no faces"):
        meshsal.Mesh(TETRA_V, np.zeros((0, 3), np.int32))
    with pytest.raises(meshsal.InputError, match="no faces"):  # every face degenerate, dropped
        meshsal.Mesh(TETRA_V, np.array([[0, 0, 1]]))


def test_dtypes_converted_or_refused():
    m = meshsal.Mesh(TETRA_V.astype(np.float32), TETRA_F.astype(np.uint16))
    np.testing.assert_array_equal(m.vertices, TETRA_V)
    m = meshsal.Mesh(TETRA_V.astype(np.int64).tolist(), TETRA_F.tolist())  # lists, integer V
    assert m.n_vertices == 4 and m.n_faces == 4
    with pytest.raises(TypeError, match="F must hold integer vertex indices, not float64"):
        meshsal.Mesh(TETRA_V, TETRA_F.astype(np.float64))
    with pytest.raises(TypeError, match="V must hold real numbers"):
        meshsal.Mesh(TETRA_V.astype(np.complex128), TETRA_F)
    with pytest.raises(TypeError):
        meshsal.Mesh(TETRA_V.astype(str), TETRA_F)


def test_options():
    with pytest.raises(TypeError, match="unexpected keyword argument 'segmnts'"):
        meshsal.compute(TETRA_V, TETRA_F, segmnts=3)
    with pytest.raises(TypeError):
        meshsal.compute(TETRA_V, TETRA_F, help=True)
    with pytest.raises(TypeError):
        meshsal.Mesh(TETRA_V, TETRA_F).describe(segments=3)  # not a describe option
    with pytest.raises(ValueError, match="^segments must be at least 1$"):
        meshsal.compute(TETRA_V, TETRA_F, segments=0)
    with pytest.raises(meshsal.OptionError, match="^sigma2 must be a positive number$"):
        meshsal.compute(TETRA_V, TETRA_F, sigma2="abc")
    with pytest.raises(ValueError, match="preset"):
        meshsal.compute(TETRA_V, TETRA_F, preset="papers")
    with pytest.raises(meshsal.OptionError, match="^segments must be a whole number, at least 1$"):
        meshsal.compute(TETRA_V, TETRA_F, segments="many")
    with pytest.raises(meshsal.OptionError, match="^no_hit_height must be a number, not 'x'$"):
        meshsal.compute(TETRA_V, TETRA_F, no_hit_height="x")
    with pytest.raises(ValueError, match="takes a value"):
        meshsal.compute(TETRA_V, TETRA_F, segments=True)
    with pytest.raises(ValueError, match="is a flag"):
        meshsal.compute(TETRA_V, TETRA_F, orthographic=1)


def test_files():
    with pytest.raises(meshsal.IOError, match="cannot open") as e:
        meshsal.read_mesh("/nonexistent/mesh.obj")
    assert isinstance(e.value, OSError)
    with pytest.raises(meshsal.InputError, match="unsupported input format"):
        meshsal.Mesh.load("mesh.xyz")
    with pytest.raises(meshsal.OptionError):
        meshsal.write_mesh("mesh.stl", TETRA_V, TETRA_F)


def test_metrics_inputs():
    with pytest.raises(meshsal.InputError):
        meshsal.metrics(np.zeros(3), np.zeros(4))
    with pytest.raises(meshsal.InputError, match="shape"):
        meshsal.metrics(np.zeros((3, 1)), np.zeros(3))
