"""Shared fixtures of the Python package's tests: the executables to compare with, the bundled
bunny, and the maps that several tests compare (each computed once per test process: the whole
run stays within seconds)."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import meshsal

SOURCE = pathlib.Path(os.environ.get("MESHSAL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
APPS = pathlib.Path(os.environ.get("MESHSAL_APPS_DIR", SOURCE / "build" / "apps"))
BUNNY = SOURCE / "data" / "bunny.obj"


def run_tool(name, *args):
    """Runs build/apps/<name> with args (strings or paths); fails the test on a non-zero exit."""
    exe = APPS / name
    if not exe.exists():
        pytest.fail(f"{exe} is not built (build the executables, or set MESHSAL_APPS_DIR)")
    r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"{name} {' '.join(map(str, args))}: exit {r.returncode}: {r.stderr}"
    return r.stdout


@pytest.fixture(scope="session")
def bunny():
    """(V, F) of data/bunny.obj."""
    return meshsal.read_mesh(BUNNY)


@pytest.fixture(scope="session")
def tool(tmp_path_factory):
    """`meshsal data/bunny.obj map.txt --keep keep`: the executable's map per input vertex ("map")
    and the folder of its stages' .om files ("keep")."""
    d = tmp_path_factory.mktemp("tool")
    run_tool("meshsal", BUNNY, d / "map.txt", "--keep", d / "keep")
    return {"map": np.loadtxt(d / "map.txt"), "txt": d / "map.txt", "keep": d / "keep"}


@pytest.fixture(scope="session")
def py_default(bunny):
    """compute(V, F): the default map."""
    return meshsal.compute(*bunny)


@pytest.fixture(scope="session")
def py_paper(bunny):
    """compute(V, F, preset="paper"): the chain's map."""
    return meshsal.compute(*bunny, preset="paper")


@pytest.fixture(scope="session")
def stages(bunny, tmp_path_factory):
    """The four stages on Mesh(V, F) in memory, each stage's .om saved on the way ("describe",
    "segment", "saliency": paths), their records ("records") and the final map ("map")."""
    d = tmp_path_factory.mktemp("stages")
    m = meshsal.Mesh(*bunny)
    out = {"records": []}
    for stage in ("describe", "segment", "saliency"):
        out["records"].append(getattr(m, stage)())
        m.save(d / f"{stage}.om")
        out[stage] = d / f"{stage}.om"
    out["records"].append(m.smooth())
    out["map"] = m.values("meshsal.saliency")
    return out
