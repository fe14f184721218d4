"""docs/python.md's Open3D example, headless, when python3-open3d is installed."""
import pytest

from docs_examples import run_example

pytest.importorskip("open3d", reason="Open3D is not installed (Debian: python3-open3d)")


def test_the_open3d_example_colours_the_bunny(tmp_path):
    import numpy as np
    import open3d as o3d

    run_example("open3d", tmp_path)
    mesh = o3d.io.read_triangle_mesh(str(tmp_path / "bunny-saliency-open3d.ply"))
    colours = np.asarray(mesh.vertex_colors)
    assert colours.shape == (8000, 3)
    assert colours.min() >= 0 and colours.max() <= 1 and colours.std(axis=0).max() > 0.05
