#!/usr/bin/python3
"""Tests of workflows/Snakefile (ctest: tests/workflow/CMakeLists.txt). Run with Debian's python3:

    /usr/bin/python3 tests/workflow/test_workflow.py CASE --source REPO --bin BUILD/apps

CASE: run (three meshes: every output, saliency.txt == `meshsal IN OUT.txt`, a second run does
nothing, a changed stage option reruns that stage and the later ones only, a ground truth's scores
in summary.csv), broken (a bad mesh is reported, the others finish, summary.csv marks it, the next
run retries it), stop (without --keep-going: the next run makes what the failure stopped), names
(collisions, hidden and output folders), slurm (the profile's --dry-run, and a real run through a
fake sbatch/sacct). Exit 77 (ctest: skipped) when snakemake is not installed. Nothing here reads
../shared."""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77
STAGE_FILES = ("describe.om", "segment.om", "saliency.om", "saliency.txt", "saliency.ply",
               "smooth.om", "saliency.png", "stats.txt")


def fail(msg):
    print(f"FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def write_off(path, verts, faces):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(faces)} 0\n")
        for v in verts:
            f.write("%.7f %.7f %.7f\n" % v)
        for t in faces:
            f.write("3 %d %d %d\n" % t)


def sphere(path, n_lat=30, n_lon=40):
    """A UV sphere with a bump (so that the map has something to find), closed."""
    verts = [(0.0, 1.0, 0.0)]
    for i in range(1, n_lat):
        th = math.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * math.pi * j / n_lon
            r = 1.0 + 0.3 * math.exp(-((th - 1.2) ** 2 + (ph - 1.0) ** 2) / 0.05)
            verts.append((r * math.sin(th) * math.cos(ph), r * math.cos(th), r * math.sin(th) * math.sin(ph)))
    verts.append((0.0, -1.0, 0.0))
    south = len(verts) - 1
    ring = lambda i, j: 1 + (i - 1) * n_lon + j % n_lon
    faces = [(0, ring(1, j + 1), ring(1, j)) for j in range(n_lon)]
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            faces += [(a, b, d), (a, d, c)]
    faces += [(south, ring(n_lat - 1, j), ring(n_lat - 1, j + 1)) for j in range(n_lon)]
    write_off(path, verts, faces)
    return len(verts)


def torus(path, n_u=40, n_v=20, R=1.0, r=0.35):
    verts, faces = [], []
    for i in range(n_u):
        u = 2 * math.pi * i / n_u
        for j in range(n_v):
            v = 2 * math.pi * j / n_v
            rr = r * (1.0 + 0.25 * math.cos(3 * u))
            verts.append(((R + rr * math.cos(v)) * math.cos(u), rr * math.sin(v), (R + rr * math.cos(v)) * math.sin(u)))
    idx = lambda i, j: (i % n_u) * n_v + j % n_v
    for i in range(n_u):
        for j in range(n_v):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1)
            faces += [(a, b, d), (a, d, c)]
    write_off(path, verts, faces)
    return len(verts)


class Env:
    def __init__(self, args):
        self.source = os.path.abspath(args.source)
        self.bin = os.path.abspath(args.bin)
        self.snakefile = os.path.join(self.source, "workflows", "Snakefile")
        self.snakemake = shutil.which("snakemake")
        self.tmp = None
        self.keep = args.keep

    def done(self):
        if not self.keep:
            shutil.rmtree(self.tmp, ignore_errors=True)

    def snakemake_run(self, inp, out, *extra, config=(), expect=0, cwd=None, env=None):
        cmd = [self.snakemake, "-s", self.snakefile, *extra, "--config", f"input={inp}",
               f"output={out}", f"bin={self.bin}", *config]
        t = time.time()
        p = subprocess.run(cmd, cwd=cwd or self.tmp, capture_output=True, text=True, env=env)
        print(f"$ {' '.join(cmd)}  ({time.time() - t:.1f} s, exit {p.returncode})")
        if expect is not None and p.returncode != expect:
            print(p.stdout[-4000:], p.stderr[-8000:], sep="\n", file=sys.stderr)
            fail(f"snakemake exited {p.returncode}, expected {expect}")
        return p

    def meshes(self, folder, bunny=True):
        os.makedirs(folder, exist_ok=True)
        names = []
        if bunny:
            shutil.copy(os.path.join(self.source, "data", "bunny.obj"), folder)
            names.append("bunny")
        os.makedirs(os.path.join(folder, "generated"), exist_ok=True)
        sphere(os.path.join(folder, "generated", "sphere.off"))
        torus(os.path.join(folder, "torus.off"))
        return names + ["generated/sphere", "torus"]


def jobs_run(p):
    """{rule: count} of the jobs a snakemake run executed (its "Job stats" table)."""
    text = p.stdout + p.stderr
    if "Nothing to be done" in text:
        return {}
    counts, inside = {}, False
    for line in text.splitlines():
        if line.startswith("Job stats:"):
            inside, counts = True, {}
            continue
        if inside:
            w = line.split()
            if not w:
                if counts:
                    inside = False
                continue
            if w[0] in ("job", "total") or set(w[0]) == {"-"}:
                continue
            counts[w[0]] = int(w[1])
    return counts


def mtimes(out, names):
    return {(n, f): os.stat(os.path.join(out, n, f)).st_mtime_ns
            for n in names for f in STAGE_FILES if os.path.exists(os.path.join(out, n, f))}


def read_summary(out):
    with open(os.path.join(out, "summary.csv"), newline="") as f:
        return {r["mesh"]: r for r in csv.DictReader(f)}


def case_run(env):
    inp, out = os.path.join(env.tmp, "in"), os.path.join(env.tmp, "out")
    names = env.meshes(inp)
    # a made-up ground truth for the torus (the layout of ../shared/data/gaze): its height
    gt = os.path.join(env.tmp, "gt")
    os.makedirs(os.path.join(gt, "per_vertex"))
    with open(os.path.join(inp, "torus.off")) as f, \
            open(os.path.join(gt, "per_vertex", "torus_fixation_time.txt"), "w") as g:
        lines = f.read().splitlines()
        n = int(lines[1].split()[0])
        for ln in lines[2:2 + n]:
            g.write("%.6f\n" % (float(ln.split()[1]) + 1.0))
    cfg = (f"ground_truth={gt}", "render_options=--width 320 --height 240")  # small pictures: faster
    p = env.snakemake_run("in", "out", "--cores", "2", config=cfg)
    for n in names:
        for f in STAGE_FILES:
            path = os.path.join(out, n, f)
            check(os.path.isfile(path) and os.path.getsize(path) > 0, f"missing or empty {path}")
        for rule in ("describe", "segment", "saliency", "smooth", "render"):
            check(os.path.isfile(os.path.join(out, n, "benchmark", rule + ".tsv")), f"no benchmark of {rule} for {n}")
    check(os.path.isfile(os.path.join(out, "torus", "eval.txt")), "no eval.txt for the torus (ground truth)")
    check(not os.path.exists(os.path.join(out, "bunny", "eval.txt")), "eval.txt without a ground truth")
    # saliency.txt is what `meshsal IN OUT.txt` writes, byte for byte
    src = {"bunny": "bunny.obj", "generated/sphere": "generated/sphere.off", "torus": "torus.off"}
    for n in names:
        ref = os.path.join(env.tmp, n.replace("/", "_") + ".txt")
        subprocess.run([os.path.join(env.bin, "meshsal"), os.path.join(inp, src[n]), ref, "-q"], check=True)
        with open(ref, "rb") as a, open(os.path.join(out, n, "saliency.txt"), "rb") as b:
            check(a.read() == b.read(), f"{n}: saliency.txt differs from `meshsal IN OUT.txt`")
    print("outputs: every file present; saliency.txt equals meshsal's for", ", ".join(names))
    s = read_summary(out)
    check(sorted(s) == sorted(names), f"summary.csv rows {sorted(s)}")
    for n in names:
        r = s[n]
        check(r["status"] == "ok", f"{n}: status {r['status']}")
        for col in ("vertices", "segments", "patches", "describe_s", "describe_peak_mib", "segment_s",
                    "saliency_s", "smooth_s", "render_s"):
            check(r[col] != "", f"{n}: summary column {col} empty")
    check(s["bunny"]["vertices"] == "8000", f"bunny vertices {s['bunny']['vertices']}")
    check(s["torus"]["lcc"] != "" and s["bunny"]["lcc"] == "", "metrics only where there is a ground truth")
    check(-1 <= float(s["torus"]["lcc"]) <= 1 and 0 <= float(s["torus"]["auc"]) <= 1, "torus metrics out of range")
    print("summary.csv:", ", ".join(f"{n} {s[n]['vertices']} vertices" for n in names),
          f"torus LCC {s['torus']['lcc']}")
    # a second run does nothing
    before = mtimes(out, names)
    p = env.snakemake_run("in", "out", "--cores", "2", config=cfg)
    check("Nothing to be done" in p.stdout + p.stderr, "the second run did something:\n" + p.stderr[-3000:])
    check(mtimes(out, names) == before, "the second run changed outputs")
    print("second run: nothing to be done")
    # one stage's options changed: that stage and the later ones rerun, the earlier ones do not
    p = env.snakemake_run("in", "out", "--cores", "2", config=cfg + ("saliency_options=--sigma2 0.2",))
    jobs = jobs_run(p)
    check(jobs.get("saliency") == 3 and jobs.get("smooth") == 3 and
          jobs.get("render") == 3 and jobs.get("eval") == 1 and "describe" not in jobs and
          "segment" not in jobs and "stats" not in jobs, f"saliency options changed: ran {jobs}")
    after = mtimes(out, names)
    for (n, f), t in before.items():
        changed = after[(n, f)] != t
        expect = f not in ("describe.om", "segment.om", "stats.txt")
        check(changed == expect, f"{n}/{f} {'rewritten' if changed else 'kept'} after a saliency option change")
    print("saliency_options changed: reran", jobs)
    p = env.snakemake_run("in", "out", "--cores", "2", config=cfg + ("saliency_options=--sigma2 0.2",))
    check("Nothing to be done" in p.stdout + p.stderr, "the same options again did something")
    # render options: only the pictures
    p = env.snakemake_run("in", "out", "--cores", "2", config=(cfg[0], "saliency_options=--sigma2 0.2",
                                                        "render_options=--width 320 --height 240 --views 2"))
    jobs = jobs_run(p)
    check(set(jobs) == {"render", "summary", "all"} and jobs["render"] == 3, f"render options changed: ran {jobs}")
    print("render_options changed: reran", jobs)


def case_broken(env):
    inp, out = os.path.join(env.tmp, "in"), os.path.join(env.tmp, "out")
    names = env.meshes(inp, bunny=False)
    with open(os.path.join(inp, "broken.off"), "w") as f:
        f.write("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # the header promises more than the file holds
    p = env.snakemake_run("in", "out", "--cores", "2", "--keep-going", expect=1)
    err = p.stdout + p.stderr
    check("Error in rule describe" in err and "broken" in err, "the failure is not reported:\n" + err[-3000:])
    for n in names:
        for f in STAGE_FILES:
            check(os.path.isfile(os.path.join(out, n, f)), f"{n}/{f} missing after another mesh failed")
    s = read_summary(out)
    check(sorted(s) == sorted(names + ["broken"]), f"summary.csv rows {sorted(s)}")
    check(s["broken"]["status"] == "failed: describe", f"broken: status {s['broken']['status']!r}")
    check("meshsal-describe: error:" in s["broken"]["error"], f"broken: error {s['broken']['error']!r}")
    check(all(s[n]["status"] == "ok" for n in names), "the other meshes are not ok in summary.csv")
    print("broken mesh reported:", s["broken"]["error"])
    # the next run tries it again (the partial summary does not pass for up to date), and only it
    before = mtimes(out, names)
    p = env.snakemake_run("in", "out", "--cores", "2", "--keep-going", expect=1)
    check("Error in rule describe" in p.stdout + p.stderr, "the rerun did not retry the broken mesh")
    check(mtimes(out, names) == before, "the rerun recomputed the meshes that had finished")
    check(read_summary(out)["broken"]["status"] == "failed: describe", "the rerun's summary")
    # fixed: the next run computes it and writes the complete summary
    sphere(os.path.join(inp, "broken.off"), 12, 16)
    env.snakemake_run("in", "out", "--cores", "2", "--keep-going")
    s = read_summary(out)
    check(all(r["status"] == "ok" for r in s.values()), "after the fix: " + str({n: r["status"] for n, r in s.items()}))
    print("after the fix: every mesh ok")


def case_stop(env):
    """Without --keep-going: the first failure stops the run; the next run makes the rest."""
    inp, out = os.path.join(env.tmp, "in"), os.path.join(env.tmp, "out")
    os.makedirs(inp)
    with open(os.path.join(inp, "a_broken.off"), "w") as f:
        f.write("garbage")
    sphere(os.path.join(inp, "b.off"), 12, 16)
    torus(os.path.join(inp, "c.off"), 16, 8)
    # one job at a time, a's describe first (the scheduler's order among ready jobs is its own)
    env.snakemake_run("in", "out", "--cores", "1", "--prioritize", "a_broken/describe.om", expect=1)
    s = read_summary(out)
    check(s["a_broken"]["status"] == "failed: describe", f"a_broken: {s['a_broken']['status']}")
    stopped = [n for n in ("b", "c") if s[n]["status"] != "ok"]
    check(stopped and all(s[n]["status"].startswith("not run") for n in stopped), f"summary {s}")
    os.remove(os.path.join(inp, "a_broken.off"))
    env.snakemake_run("in", "out", "--cores", "2")
    s = read_summary(out)
    check(sorted(s) == ["b", "c"] and all(r["status"] == "ok" for r in s.values()), f"after removing it: {s}")
    print("stopped at the first failure:", ", ".join(stopped), "not run; the next run made them")


def case_names(env):
    sys.path.insert(0, os.path.join(env.source, "workflows", "scripts"))
    sys.dont_write_bytecode = True
    import meshsal_workflow as mw
    root = os.path.join(env.tmp, "in")
    for rel in ("a/x.off", "b/x.off", "c/y.obj", "c/y.OFF", "z.stl", ".hidden/h.obj", "out/o.om",
                "notes.txt", "c/.dot.ply"):
        os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
        open(os.path.join(root, rel), "w").close()
    got = mw.find_meshes(root, exclude=os.path.join(root, "out"))
    want = {"a/x": "a/x.off", "b/x": "b/x.off", "c/y.OFF": "c/y.OFF", "c/y.obj": "c/y.obj", "z": "z.stl"}
    check(got == {k: os.path.join(root, v) for k, v in want.items()}, f"names {got}")
    check(list(got) == sorted(got), "names not sorted")
    print("names:", list(got))


def case_slurm(env):
    inp = os.path.join(env.tmp, "in")
    os.makedirs(inp)
    sphere(os.path.join(inp, "sphere.off"), 12, 16)  # one small mesh: each cluster job is a snakemake
    profile = os.path.join(env.source, "workflows", "profiles", "slurm")
    p = env.snakemake_run("in", "out", "--dry-run", "--profile", profile)
    text = p.stdout + p.stderr
    check("rule describe" in text and "mem_mb=" in text and "runtime=" in text, "dry-run lists no jobs:\n" + text[-2000:])
    check(not os.path.exists(os.path.join(env.tmp, "out", "sphere")), "the dry-run wrote outputs")
    print("slurm profile: --dry-run passes")
    # the same profile for real, through a fake sbatch/sacct that run each job script here
    fake = os.path.join(env.tmp, "fake-slurm")
    os.makedirs(os.path.join(fake, "bin"))
    with open(os.path.join(fake, "bin", "sbatch"), "w") as f:
        f.write("""#!/bin/bash
dir=${FAKE_SLURM:?}
for a in "$@"; do case "$a" in --mem=*|--time=*|--cpus-per-task=*) echo "$a" >> "$dir/requests";; esac; done
id=$(( $(cat "$dir/next" 2>/dev/null || echo 1000) + 1 )); echo $id > "$dir/next"
echo RUNNING > "$dir/$id"
script="${@: -1}"
( if bash "$script" > "$dir/$id.log" 2>&1; then s=COMPLETED; else s=FAILED; fi; echo $s > "$dir/$id.tmp"; mv "$dir/$id.tmp" "$dir/$id" ) < /dev/null > /dev/null 2>&1 &
echo $id
""")
    with open(os.path.join(fake, "bin", "sacct"), "w") as f:  # sacct -j ID -X -n -P -o State
        f.write('#!/bin/bash\ncat "${FAKE_SLURM:?}/$2"\n')
    with open(os.path.join(fake, "bin", "scancel"), "w") as f:
        f.write("#!/bin/bash\nexit 0\n")
    for exe in ("sbatch", "sacct", "scancel"):
        os.chmod(os.path.join(fake, "bin", exe), 0o755)
    # CI=true: Snakemake's cluster executor then polls every second instead of every 10
    run_env = dict(os.environ, FAKE_SLURM=fake, CI="true",
                   PATH=os.path.join(fake, "bin") + os.pathsep + os.environ["PATH"])
    env.snakemake_run("in", "out", "--profile", profile, "--jobs", "4", "--latency-wait", "5", env=run_env)
    s = read_summary(os.path.join(env.tmp, "out"))
    check(sorted(s) == ["sphere"] and all(r["status"] == "ok" for r in s.values()), f"cluster run: {s}")
    with open(os.path.join(fake, "requests")) as f:
        req = f.read().split()
    check(any(r.startswith("--mem=") for r in req) and "--cpus-per-task=2" in req, f"sbatch requests {set(req)}")
    check(os.path.isdir(os.path.join(env.tmp, "out", "slurm")), "no OUTPUT/slurm folder for the job logs")
    print("slurm profile through a fake sbatch:", len([r for r in req if r.startswith("--mem=")]), "jobs, requests",
          sorted(set(req)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=("run", "broken", "stop", "names", "slurm"))
    ap.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    ap.add_argument("--bin", required=True)
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = ap.parse_args()
    env = Env(args)
    if args.case != "names" and not env.snakemake:
        print("SKIPPED: snakemake is not installed (apt-get install snakemake; scripts/setup.sh does)")
        sys.exit(SKIP)
    env.tmp = tempfile.mkdtemp(prefix="meshsal-workflow-")
    t = time.time()
    try:
        globals()["case_" + args.case](env)
    finally:
        print(f"{args.case}: {time.time() - t:.1f} s, in {env.tmp}{' (kept)' if env.keep else ''}")
        env.done()


if __name__ == "__main__":
    main()
