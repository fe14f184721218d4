"""meshsal: per-vertex mesh saliency (absorbing Markov chains over Zernike patches) on NumPy arrays.

    import meshsal
    V, F = meshsal.read_mesh("data/bunny.obj")      # float64 (n, 3), int32 (m, 3)
    s = meshsal.compute(V, F)                        # float64 (n,) in [0, 1], as `meshsal IN OUT.txt`
    s = meshsal.compute(V, F, preset="paper", segments=40)

    mesh = meshsal.Mesh(V, F)                        # or meshsal.Mesh.load("stage.om")
    mesh.describe(); mesh.segment(); mesh.saliency(); mesh.smooth()
    mesh.values("meshsal.saliency")                  # == compute(V, F)
    mesh.property("meshsal.patch")                   # int32 view per mesh vertex
    mesh.save("smooth.om")                           # read by the executables

Options are the executables' flags with _ for - (an unknown one raises TypeError, a refused value
meshsal.OptionError, a ValueError). Errors: meshsal.Error and its subclasses InputError (also a
ValueError), MissingPropertyError, IOError (also an OSError), OptionError, SolverError. The contract
is docs/python.md.
"""
from ._meshsal import (  # noqa: F401
    Error,
    InputError,
    IOError,
    Mesh,
    MissingPropertyError,
    OptionError,
    SolverError,
    __version__,
    compute,
    metrics,
    read_mesh,
    write_mesh,
)

__all__ = [
    "Error", "InputError", "IOError", "Mesh", "MissingPropertyError", "OptionError", "SolverError",
    "compute", "metrics", "read_mesh", "write_mesh",
]
