#!/usr/bin/python3
"""benchmarks/make_dense_gaze.py GAZE OUT [--levels K] [--rotate]

A dense copy of a gaze dataset (../shared/data/gaze) for measuring what an option does on meshes
finer than the dev meshes. Each mesh is Loop-subdivided K times (Open3D's subdivide_loop, which
keeps the input vertices first, in order, though its smoothing moves them: by 0.1 % of the
diagonal at the median, 13 % at worst on the sofa's sharp spots). The ground truth stays on those
vertices, and every new
vertex gets nan (no value), so the scores count the human data only. With --rotate, the copies are
also rotated, scaled by 1.7 and translated: the same human data on a moved mesh, to show how much
a score moves with the file's axes alone.

Writes OUT/meshes/<name>.obj and OUT/per_vertex/<name>_fixation_time.txt. Score the copy with
`meshsal-eval --dataset OUT [options]`. Needs Debian's python3 with python3-numpy and Open3D
(/usr/bin/python3 here). The data stay outside the repository: OUT is yours to delete.
"""
import argparse
import os
import sys

import numpy as np

try:
    import open3d as o3d
except ImportError:
    sys.exit("make_dense_gaze.py: needs Open3D (Debian's /usr/bin/python3 has it)")


def rotation():
    a, b = 0.7, 0.4
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return rz @ rx


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    ap.add_argument("gaze")
    ap.add_argument("out")
    ap.add_argument("--levels", type=int, default=2)
    ap.add_argument("--rotate", action="store_true")
    args = ap.parse_args()
    meshes = os.path.join(args.gaze, "meshes")
    if not os.path.isdir(meshes):
        sys.exit(f"make_dense_gaze.py: {meshes} not found")
    os.makedirs(os.path.join(args.out, "meshes"), exist_ok=True)
    os.makedirs(os.path.join(args.out, "per_vertex"), exist_ok=True)
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    for f in sorted(os.listdir(meshes)):
        if not f.endswith(".obj"):
            continue
        name = f[:-4]
        gt = np.loadtxt(os.path.join(args.gaze, "per_vertex", f"{name}_fixation_time.txt"))
        m = o3d.io.read_triangle_mesh(os.path.join(meshes, f))
        n0 = len(m.vertices)
        if len(gt) != n0:
            sys.exit(f"make_dense_gaze.py: {name}: {len(gt)} ground-truth values for {n0} vertices")
        s = m.subdivide_loop(number_of_iterations=args.levels)
        v = np.asarray(s.vertices)
        if args.rotate:
            s.vertices = o3d.utility.Vector3dVector(v @ rotation().T * 1.7 + np.array([0.3, -2.0, 5.0]))
        o3d.io.write_triangle_mesh(os.path.join(args.out, "meshes", f), s, write_vertex_normals=False,
                                   write_vertex_colors=False, write_triangle_uvs=False)
        g = np.full(len(v), np.nan)
        g[:n0] = gt
        np.savetxt(os.path.join(args.out, "per_vertex", f"{name}_fixation_time.txt"), g, fmt="%.9g")
        print(f"{name}: {n0} -> {len(v)} vertices", file=sys.stderr)


if __name__ == "__main__":
    main()
