#!/usr/bin/python3
"""The binding's cost on the whole job: meshsal.compute() against the executable on one mesh.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_python.py [MESH] [--runs N]

MESH defaults to ../shared/data/meshes/psb_361_vase.off when present, else data/bunny.obj.
Prints the medians of N runs (default 5), wall seconds and CPU seconds (user + system, every
thread; steadier than wall time on a busy machine), of:
  - the executable as a process: `build/apps/meshsal MESH OUT.txt` (reading and writing included);
  - compute(path): the same job in this process, the map returned as an array;
  - read_mesh + compute(V, F): the arrays built into a mesh by the binding;
and the binding's overhead relative to the executable (target: within 5 %); then, steadier than
the whole job on a busy machine, the binding's own work: building the mesh from arrays
(Mesh(V, F)) beside reading the file (Mesh.load, what the executable does). The runs alternate
(executable, compute(path), compute(V, F)) so that the machine's drift hits all three alike.
"""
import argparse
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "build" / "python"))
import meshsal  # noqa: E402


def main():
    vase = ROOT.parent / "shared" / "data" / "meshes" / "psb_361_vase.off"
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", nargs="?", default=str(vase if vase.exists() else ROOT / "data" / "bunny.obj"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--exe", default=str(ROOT / "build" / "apps" / "meshsal"))
    a = ap.parse_args()

    names = ("executable", "compute(path)", "compute(V, F)")
    wall = {n: [] for n in names}
    cpu = {n: [] for n in names}

    def cpu_seconds():
        r = [resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
        return sum(x.ru_utime + x.ru_stime for x in r)

    def timed(name, work):
        c, t = cpu_seconds(), time.perf_counter()
        work()
        wall[name].append(time.perf_counter() - t)
        cpu[name].append(cpu_seconds() - c)

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.txt")
        subprocess.run([a.exe, a.mesh, out], check=True)  # warm-up: the page cache, the allocator
        meshsal.compute(a.mesh)
        for _ in range(a.runs):
            timed("executable", lambda: subprocess.run([a.exe, a.mesh, out], check=True))
            timed("compute(path)", lambda: meshsal.compute(a.mesh))
            timed("compute(V, F)", lambda: meshsal.compute(*meshsal.read_mesh(a.mesh)))
    V, F = meshsal.read_mesh(a.mesh)
    print(f"mesh {a.mesh}: {len(V)} vertices, {len(F)} triangles; medians of {a.runs} runs")
    for label, times in (("wall s", wall), ("CPU s", cpu)):
        base = statistics.median(times["executable"])
        for name in names:
            m = statistics.median(times[name])
            rel = "" if name == "executable" else f"  ({100 * (m - base) / base:+.1f} % against the executable)"
            print(f"  {label:6s} {name:14s} {m:.3f}  [{' '.join(f'{x:.3f}' for x in times[name])}]{rel}")
    build, load = [], []
    for _ in range(5 * a.runs):
        t = time.perf_counter()
        meshsal.Mesh(V, F)
        build.append(time.perf_counter() - t)
        t = time.perf_counter()
        meshsal.Mesh.load(a.mesh)
        load.append(time.perf_counter() - t)
    b, r = statistics.median(build), statistics.median(load)
    print(f"  the binding's own work (medians of {5 * a.runs}): Mesh(V, F) {b:.4f} s, Mesh.load {r:.4f} s: "
          f"{b - r:+.4f} s, {100 * (b - r) / statistics.median(wall['executable']):+.1f} % of the executable's time")

if __name__ == "__main__":
    main()
