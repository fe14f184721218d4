"""Helpers of workflows/Snakefile: finding the meshes and naming them, the vertex estimate behind the
rules' resources, and summary.csv (which also runs when some meshes failed)."""
import csv
import functools
import json
import math
import os
import re

EXTENSIONS = (".obj", ".off", ".ply", ".stl", ".om")
EXECUTABLES = ("meshsal-describe", "meshsal-segment", "meshsal-saliency", "meshsal-smooth",
               "meshsal-render", "meshsal-inspect", "meshsal-eval")
# the jobs of one mesh in pipeline order: (rule, its output, the rule whose output it reads)
STAGES = (("describe", "describe.om", None), ("segment", "segment.om", "describe"),
          ("saliency", "saliency.om", "segment"), ("smooth", "saliency.txt", "saliency"),
          ("render", "saliency.png", "smooth"),
          ("stats", "stats.txt", "segment"), ("eval", "eval.txt", "smooth"))
# the smooth job's other outputs (one meshsal-smooth run writes the three)
SMOOTH_ALSO = ("saliency.ply", "smooth.om")
PER_MESH_OUTPUTS = tuple(out for rule, out, _ in STAGES if rule != "eval") + SMOOTH_ALSO
TIMED_RULES = ("describe", "segment", "saliency", "smooth", "render", "eval")
METRICS = (("lcc", "LCC"), ("lcc_area", "LCC_area"), ("auc", "AUC"), ("nss", "NSS"), ("kld", "KLD"))


class NameCollision(ValueError):
    pass


def find_meshes(root, exclude=None):
    """{name: absolute path} of every mesh under root, sorted by name.

    A mesh's name is its path relative to root without the extension ("chairs/c1" for
    root/chairs/c1.off), so the same file name in two folders gives two names. Files of one folder
    that differ only in the extension (c1.obj, c1.off) are all named with their extension instead
    ("chairs/c1.obj", "chairs/c1.off"). Hidden folders and files (.snakemake, .git) and the
    folder `exclude` (the workflow's output, when it lies inside root) are skipped."""
    root = os.path.abspath(root)
    exclude = os.path.realpath(exclude) if exclude else None
    found = []
    for folder, dirs, files in os.walk(root, followlinks=True):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and
                         os.path.realpath(os.path.join(folder, d)) != exclude)
        for f in sorted(files):
            if not f.startswith(".") and f.lower().endswith(EXTENSIONS):
                found.append(os.path.relpath(os.path.join(folder, f), root).replace(os.sep, "/"))
    by_stem = {}
    for rel in found:
        by_stem.setdefault(os.path.splitext(rel)[0], []).append(rel)
    meshes = {}
    for stem, rels in by_stem.items():
        for rel in rels:
            name = stem if len(rels) == 1 else rel
            if name in meshes:
                raise NameCollision(f"two meshes would be named {name!r}: {meshes[name]} and "
                                    f"{os.path.join(root, rel)} (rename one)")
            meshes[name] = os.path.join(root, rel)
    return dict(sorted(meshes.items()))


def ground_truth_file(folder, mesh_path):
    """folder/per_vertex/<stem>_fixation_time.txt (the layout of ../shared/data/gaze) if it exists."""
    if not folder:
        return ""
    stem = os.path.splitext(os.path.basename(mesh_path))[0]
    gt = os.path.join(folder, "per_vertex", stem + "_fixation_time.txt")
    return gt if os.path.isfile(gt) else ""


@functools.lru_cache(maxsize=None)
def estimate_vertices(path):
    """The input's vertex count, for the resources of its jobs: read from the header of an OFF or
    PLY, estimated from the size otherwise (generously: bytes per vertex at the low end seen)."""
    try:
        size = os.path.getsize(path)
        ext = os.path.splitext(path)[1].lower()
        with open(path, "rb") as f:
            head = f.read(4096)
        if ext == ".off":
            words = re.sub(rb"#[^\n]*", b"", head).split()
            if words and words[0].endswith(b"OFF") and len(words) > 1:
                return int(words[1])
        elif ext == ".ply":
            m = re.search(rb"element\s+vertex\s+(\d+)", head)
            if m:
                return int(m.group(1))
        elif ext == ".stl":
            ascii_stl = head.lstrip().startswith(b"solid") and b"facet" in head
            return size // 400 if ascii_stl else max(size - 84, 0) // 90
        elif ext == ".om":
            return size // 80  # a bare .om: ~96 bytes a vertex; a stage's .om more
        return size // 50  # OBJ: 58-73 bytes a vertex (vertex line + two faces) on the test data
    except (OSError, ValueError):
        return 100_000


# Peak memory (MiB) of each stage at one thread, measured with /usr/bin/time on psb_361_vase (15 K
# vertices), igea (134 K) and igea Loop-subdivided once (537 K): a base plus a cost per vertex
# (describe 13 / 67 / 249 MiB, segment 26 / 116 / 441, saliency 30 / 87 / 329, smooth 30 / 104 /
# 390, render 20 / 91 / 347). The rules ask for 1.5x the fit, rounded up to 100 MB, and that
# again on each retry (--restart-times).
MEMORY = {  # stage: (base MiB, MiB per 1000 vertices)
    "describe": (20, 0.55), "segment": (30, 0.90), "saliency": (30, 0.65),
    "smooth": (30, 0.80), "render": (30, 0.70), "stats": (20, 0.65), "eval": (30, 0.65),
}
# wall seconds per 1000 vertices at one thread, generously (describe: 9 s at 1.2 M with 2 threads)
SECONDS = {"describe": 0.02, "segment": 0.02, "saliency": 0.003, "smooth": 0.01, "render": 0.012,
           "stats": 0.002, "eval": 0.005}


def mem_mb(stage, vertices, attempt=1):
    base, per_k = MEMORY[stage]
    return int(math.ceil((base + per_k * vertices / 1000.0) * 1.5 * attempt / 100.0) * 100)


def runtime_min(stage, vertices, attempt=1):
    """Slurm time limit in minutes: 10 plus 4x the expected time."""
    return int(10 + math.ceil(4 * SECONDS[stage] * vertices / 1000.0 / 60.0)) * attempt


# ---- summary.csv ---------------------------------------------------------------------------------

def _read(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read()
    except OSError:
        return None


def _benchmark(name, rule):
    """(seconds, peak MiB) of a rule's job: the benchmark file's wall time; the peak resident memory
    that /usr/bin/time measured when there is one, else the benchmark's sampled max_rss."""
    seconds = peak = ""
    text = _read(f"{name}/benchmark/{rule}.tsv")
    if text:
        rows = list(csv.DictReader(text.splitlines(), delimiter="\t"))
        if rows:
            seconds = _num(rows[-1].get("s"), 3)
            peak = _num(rows[-1].get("max_rss"), 1)
    text = _read(f"{name}/benchmark/{rule}.time")
    if text and text.strip():
        last = text.strip().splitlines()[-1].split()
        if len(last) == 2:
            try:
                peak = f"{int(last[1]) / 1024.0:.1f}"
            except ValueError:
                pass
    return seconds, peak


def _num(v, digits):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return ""
    return "" if math.isnan(x) else f"{x:.{digits}f}"


def _stats(text):
    out = {}
    m = re.search(r"^\s*vertices \d+ \(input file: (\d+)\)", text, re.M)
    if m:
        out["vertices"] = m.group(1)
    m = re.search(r"meshsal\.run\.segment\s.*?value=(\{.*\})\s*$", text, re.M)
    if m:
        try:
            results = json.loads(m.group(1)).get("results", {})
            out["segments"] = str(results.get("segments", ""))
            out["patches"] = str(results.get("patches", ""))
        except ValueError:
            pass
    return out


def _error_line(name, rule):
    text = _read(f"{name}/log/{rule}.log")
    if text is None:
        return None
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()]
    return (errors or lines or [f"no message (see {name}/log/{rule}.log)"])[-1]


def mesh_row(name, path, has_gt):
    row = {"mesh": name, "input": path, "status": "ok", "error": ""}
    problems = []
    for rule, out, needs in STAGES:
        if rule == "eval" and not has_gt:
            continue
        if os.path.exists(f"{name}/{out}"):
            continue
        upstream = dict((r, o) for r, o, _ in STAGES).get(needs)
        if upstream and not os.path.exists(f"{name}/{upstream}"):
            continue  # not run because an earlier stage did not finish
        err = _error_line(name, rule)
        problems.append((rule, err))
    if problems:
        failed = [(r, e) for r, e in problems if e is not None]
        if failed:
            row["status"] = "failed: " + " ".join(r for r, _ in failed)
            row["error"] = failed[0][1]
        else:
            row["status"] = "not run: " + " ".join(r for r, _ in problems)
    row.update(_stats(_read(f"{name}/stats.txt") or ""))
    outputs = dict((r, o) for r, o, _ in STAGES)
    for rule in TIMED_RULES:  # the figures of the jobs that finished (not of a failed attempt)
        if os.path.exists(f"{name}/{outputs[rule]}"):
            row[f"{rule}_s"], row[f"{rule}_peak_mib"] = _benchmark(name, rule)
    if has_gt:
        text = _read(f"{name}/eval.txt") or ""
        for key, label in METRICS:
            m = re.search(rf"^{label} (\S+)$", text, re.M)
            row[key] = m.group(1) if m else ""
    return row


def columns():
    cols = ["mesh", "status", "error", "vertices", "segments", "patches"]
    for rule in TIMED_RULES:
        cols += [f"{rule}_s", f"{rule}_peak_mib"]
    return cols + [k for k, _ in METRICS] + ["input"]


def write_summary(path, meshes, ground_truth, stale=False):
    """summary.csv (in the output folder, the working directory): one row per mesh, sorted by name;
    metrics are empty without a ground truth, times and counts are empty for stages that did not
    finish, and `status` is ok, `failed: <rules>` (with the first one's error line) or `not run`.
    stale: date the file 1970 (the onerror handler's summary: out of date for the next run)."""
    rows = [mesh_row(n, p, n in ground_truth) for n, p in meshes.items()]
    cols = columns()
    tmp = path + ".tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in cols})
    if stale:
        os.utime(tmp, (1, 1))  # not 0: Snakemake reads a time of 0 as "none" and skips the check
    os.replace(tmp, path)
    return rows
