"""meshsal.Mesh: the stages one by one, their .om files and the executables'."""
import numpy as np
import pytest

import meshsal
from conftest import run_tool


def test_stage_by_stage_equals_compute(stages, py_default):
    np.testing.assert_array_equal(stages["map"], py_default)
    records = stages["records"]
    assert [r["stage"] for r in records] == ["describe", "segment", "saliency", "smooth"]
    assert records[1]["results"]["patches"] > 0 and records[0]["options"]["grid"] == 16
    assert records[3]["fusion"]["stage"] == "fusion"


def test_stage_by_stage_equals_compute_with_the_paper_preset(stages, py_paper):
    m = meshsal.Mesh.load(stages["saliency"])  # (through the .om, as the executables' pipe)
    record = m.smooth(preset="paper")
    assert "fusion" not in record
    np.testing.assert_array_equal(m.values("meshsal.saliency"), py_paper)


def test_the_om_files_go_both_ways(stages, py_default, tmp_path):
    # Python's describe.om -> meshsal-segment gives Python's segment.om
    run_tool("meshsal-segment", stages["describe"], tmp_path / "segment.om")
    tool = meshsal.Mesh.load(tmp_path / "segment.om")
    python = meshsal.Mesh.load(stages["segment"])
    for name in ("meshsal.patch", "meshsal.segment", "meshsal.zernike"):
        np.testing.assert_array_equal(tool.property(name), python.property(name))
    # the executable's segment.om -> Python's saliency -> meshsal-smooth gives compute's map
    tool.saliency()
    tool.save(tmp_path / "saliency.om")
    run_tool("meshsal-smooth", tmp_path / "saliency.om", tmp_path / "map.txt")
    np.testing.assert_allclose(np.loadtxt(tmp_path / "map.txt"), py_default, rtol=0, atol=1e-6)


def test_the_executables_om_loads_with_every_property(tool, stages):
    m = meshsal.Mesh.load(tool["keep"] / "saliency.om")
    names = m.properties()
    assert all(n.startswith("meshsal.") for n in names)
    for p in ("meshsal.zernike", "meshsal.segment", "meshsal.patch", "meshsal.saliency_foreground",
              "meshsal.seed", "meshsal.run.saliency", "meshsal.source_vertex_count"):
        assert p in names
    z = m.property("meshsal.zernike")
    assert z.shape == (m.n_vertices, 25) and z.dtype == np.float32
    assert m.property("meshsal.segment").dtype == np.int32
    assert m.property("meshsal.saliency_foreground").dtype == np.float32
    assert m.record("saliency")["stage"] == "saliency" and m.record("smooth") is None
    assert isinstance(m.property("meshsal.run.describe"), str)
    assert m.property("meshsal.source_vertex_count") == 8000 == m.n_source
    np.testing.assert_array_equal(z, meshsal.Mesh.load(stages["saliency"]).property("meshsal.zernike"))


def test_maps_and_ids_are_views_that_outlive_the_mesh(stages):
    m = meshsal.Mesh.load(stages["saliency"])
    m.smooth(preset="paper")
    a = m.property("meshsal.saliency")
    b = m.property("meshsal.saliency")
    assert np.shares_memory(a, b) and a.base is not None
    assert a.dtype == np.float32 and a.shape == (m.n_vertices,) and not a.flags.writeable
    with pytest.raises(ValueError):
        a[0] = 1
    ids = m.property("meshsal.patch")
    before = a.copy()
    m.smooth(preset="paper", spread=3.0)  # rewrites meshsal.saliency: earlier views keep their values
    np.testing.assert_array_equal(a, before)
    assert not np.array_equal(m.property("meshsal.saliency"), before)
    V = m.vertices
    del m
    assert ids.max() > 0 and np.isfinite(a).all() and V.shape == (8000, 3)


def test_a_missing_stage_is_refused(bunny):
    m = meshsal.Mesh(*bunny)
    with pytest.raises(meshsal.MissingPropertyError, match="meshsal-describe") as e:
        m.segment()
    assert isinstance(e.value, meshsal.InputError) and isinstance(e.value, ValueError)
    assert e.value.property == "meshsal.zernike" and e.value.stage == "describe"
    with pytest.raises(meshsal.MissingPropertyError):
        m.property("meshsal.patch")
    with pytest.raises(KeyError):
        m.property("no.such.property")
    with pytest.raises(meshsal.MissingPropertyError):
        m.smooth()
    with pytest.raises(meshsal.MissingPropertyError):
        m.saliency()
