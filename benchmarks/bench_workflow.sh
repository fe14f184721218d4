#!/usr/bin/env bash
# benchmarks/bench_workflow.sh [--data DIR] [--bin DIR] [--cores N] [--only N] [--keep DIR]
#
# The dataset workflow (workflows/Snakefile) against the plain loop, on the meshes of
# ../shared/data/meshes (18 meshes, 1.7 K to 134 K vertices), and prints:
#   1. one after the other with the all-in-one meshsal, the map as .txt only (each run uses every
#      core: -j 0, the default);
#   2. the same loop with --keep (describe.om, segment.om, saliency.om written too): the cost of
#      writing the intermediates in one process;
#   3. snakemake --cores N (default 2): each stage a job of one thread, N jobs at once, every output
#      kept (the three .om, saliency.txt/.ply/.png, stats); the sum of its jobs' seconds per rule
#      (from the benchmark files, summary.csv) and the disk used.
# Each with its wall and CPU seconds (user + system, children included) and the load average at its
# start (these 2-core machines are shared: CPU seconds are the steadier figure).
# --only N: the first N meshes (sorted by name). Prints SKIPPED when the data folder is absent.
# Run it when the machine is otherwise idle; one run of each (about 2-4 minutes on 2 cores).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
data="$root/../shared/data/meshes"
bin="$root/build/apps"
cores=2
only=0
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift ;;
    --bin) bin="$2"; shift ;;
    --cores) cores="$2"; shift ;;
    --only) only="$2"; shift ;;
    --keep) keep="$2"; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "bench_workflow.sh: unknown argument $1" >&2; exit 64 ;;
  esac
  shift
done
if [ ! -d "$data" ]; then
  echo "SKIPPED: $data is absent (the benchmark needs ../shared/data/meshes)"
  exit 0
fi
if ! command -v snakemake > /dev/null; then
  echo "SKIPPED: snakemake is not installed (apt-get install snakemake)"
  exit 0
fi
[ -x "$bin/meshsal" ] || { echo "bench_workflow.sh: no $bin/meshsal (build first)" >&2; exit 1; }

if [ -n "$keep" ]; then work="$(mkdir -p "$keep" && cd "$keep" && pwd)"
else work="$(mktemp -d /tmp/meshsal-bench-workflow.XXXXXX)"; fi
bin="$(cd "$bin" && pwd)"
mkdir -p "$work/in" "$work/loop" "$work/keep"
[ -n "$keep" ] || trap 'rm -rf "$work"' EXIT
mapfile -t meshes < <(find "$data" -maxdepth 1 -type f \( -iname '*.obj' -o -iname '*.off' -o -iname '*.ply' \
                        -o -iname '*.stl' -o -iname '*.om' \) | sort)
[ "$only" -gt 0 ] && meshes=("${meshes[@]:0:$only}")
for m in "${meshes[@]}"; do ln -sf "$m" "$work/in/"; done
n=${#meshes[@]}

echo "bench_workflow: $n meshes of $data, $(nproc) cores, $(date -u '+%Y-%m-%d %H:%M UTC')"
loop_plain() { for m in "${meshes[@]}"; do b=$(basename "$m"); "$bin/meshsal" "$m" "$work/loop/${b%.*}.txt" -q; done; }
loop_keep() {
  for m in "${meshes[@]}"; do
    b=$(basename "$m"); "$bin/meshsal" "$m" "$work/keep/${b%.*}.txt" --keep "$work/keep/${b%.*}" -q
  done
}
workflow() {
  (cd "$work" && snakemake -s "$root/workflows/Snakefile" --cores "$cores" --keep-going --quiet \
    --config input="$work/in" output="$work/wf" bin="$bin") > "$work/snakemake.log" 2>&1 || {
    echo "snakemake failed (see $work/snakemake.log; --keep DIR keeps it)" >&2; tail -20 "$work/snakemake.log" >&2; return 1; }
}
# wall, user and system seconds of each (bash's time: children included); the load average beside
# them says how busy the machine was
TIMEFORMAT='%R %U %S'
phase() { local l; l=$(cut -d" " -f1 /proc/loadavg); { time "$1"; } 2> "$work/$1.time"; echo "$l" >> "$work/$1.time"; }
phase loop_plain
phase loop_keep
phase workflow
same=0
for m in "${meshes[@]}"; do
  b=$(basename "$m"); cmp -s "$work/loop/${b%.*}.txt" "$work/wf/${b%.*}/saliency.txt" && same=$((same + 1))
done
row() {  # label, phase, folder
  read -r wall user sys < <(head -n 1 "$work/$2.time")
  load=$(tail -n 1 "$work/$2.time")
  echo "| $1 | $wall | $(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.1f", u + s }') | $(du -sh --exclude=.snakemake "$3" | cut -f1) | $load |"
}
echo
echo "| run | wall s | CPU s | disk | load before |"
echo "|---|---|---|---|---|"
row "meshsal, one mesh after the other, .txt" loop_plain "$work/loop"
row "the same with --keep (three .om a mesh)" loop_keep "$work/keep"
row "snakemake --cores $cores, every output kept" workflow "$work/wf"
echo
echo "saliency.txt identical to meshsal's: $same of $n meshes"
/usr/bin/python3 - "$work/wf/summary.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
rules = ["describe", "segment", "saliency", "smooth", "render"]
tot = {r: sum(float(x[f"{r}_s"] or 0) for x in rows) for r in rules}
peak = {r: max(float(x[f"{r}_peak_mib"] or 0) for x in rows) for r in rules}
print("workflow jobs, summed over the meshes (benchmark files; one thread a job):")
print("| rule | " + " | ".join(rules) + " | stages (describe..smooth) | all |")
print("|---|" + "---|" * (len(rules) + 2))
print("| seconds | " + " | ".join(f"{tot[r]:.1f}" for r in rules) +
      f" | {sum(tot[r] for r in rules[:4]):.1f} | {sum(tot.values()):.1f} |")
print("| largest peak MiB | " + " | ".join(f"{peak[r]:.0f}" for r in rules) + " | | |")
print("status:", ", ".join(sorted({x['status'] for x in rows})))
PY
