"""meshsal.metrics against meshsal-eval on a real map and a generated ground truth."""
import numpy as np

import meshsal
from conftest import BUNNY, run_tool


def test_metrics_equal_meshsal_eval(bunny, tool, tmp_path):
    V, F = bunny
    gt = (V[:, 1] - V[:, 1].min()) ** 2  # a ground truth: the squared height, some vertices unknown
    gt[::13] = np.nan
    np.savetxt(tmp_path / "gt.txt", gt, fmt="%.9g")
    out = run_tool("meshsal-eval", tool["txt"], tmp_path / "gt.txt", "--mesh", BUNNY)
    printed = dict(line.split(" ", 1) for line in out.splitlines() if " " in line)
    scores = meshsal.metrics(np.loadtxt(tool["txt"]), np.loadtxt(tmp_path / "gt.txt"),
                             areas=meshsal.Mesh(V, F).vertex_areas())
    for key, name in (("lcc", "LCC"), ("lcc_area", "LCC_area"), ("auc", "AUC"), ("nss", "NSS"), ("kld", "KLD")):
        assert abs(scores[key] - float(printed[name])) <= 1e-6, (key, scores[key], printed[name])
    assert scores["scored"] == int(printed["scored"]) and scores["positives"] == int(printed["positives"])
    assert np.isnan(meshsal.metrics(tool["map"], gt)["lcc_area"])
