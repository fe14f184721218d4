#!/usr/bin/env bash
# benchmarks/bench_job.sh [--runs N] [--base BIN] [--bin BIN] [--args "FLAGS"] MESH...
#
# The whole job as a user runs it, one process a run (`meshsal MESH out.txt`, /usr/bin/time): for
# each mesh, the median wall seconds and the median peak resident memory (MiB) over N runs
# (default 5). With --base BIN, an older meshsal binary runs alternately with this one (base,
# new, base, new, ...), so that both see the same spells of these noisy machines, and every run's
# output is compared with `cmp`: "same" when both binaries wrote the same bytes each time.
# --bin: the binary measured (default build/apps/meshsal); --args: flags for both, quoted.
# Prints one Markdown row per mesh. The README's "where the speed targets stand" comes from it.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
bin="$root/build/apps/meshsal"
base=""
runs=5
args=""
meshes=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift ;;
    --base) base="$2"; shift ;;
    --bin) bin="$2"; shift ;;
    --args) args="$2"; shift ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench_job.sh: unknown option $1" >&2; exit 64 ;;
    *) meshes+=("$1") ;;
  esac
  shift
done
[ ${#meshes[@]} -gt 0 ] || { echo "bench_job.sh: give at least one mesh" >&2; exit 64; }
[ -x "$bin" ] || { echo "bench_job.sh: no executable $bin (build first)" >&2; exit 66; }
[ -z "$base" ] || [ -x "$base" ] || { echo "bench_job.sh: no executable $base" >&2; exit 66; }
[ -x /usr/bin/time ] || { echo "bench_job.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 69; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/meshsal-bench-job.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

median() { sort -g | awk '{a[NR] = $1} END {if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

# one run: binary, mesh, output file, times file (appends "wall_s peak_kb")
run_one() {
  # shellcheck disable=SC2086
  /usr/bin/time -f "%e %M" -o "$4" -a "$1" "$2" "$3" $args -q
}

if [ -n "$base" ]; then
  echo "| mesh | vertices | base: wall s | base: peak MiB | new: wall s | new: peak MiB | outputs |"
  echo "|---|---|---|---|---|---|---|"
else
  echo "| mesh | vertices | wall s | peak MiB |"
  echo "|---|---|---|---|"
fi
for mesh in "${meshes[@]}"; do
  [ -f "$mesh" ] || { echo "bench_job.sh: no mesh $mesh" >&2; exit 66; }
  : >"$tmp/new.times"; : >"$tmp/base.times"
  same=same
  for ((i = 0; i < runs; i++)); do
    if [ -n "$base" ]; then run_one "$base" "$mesh" "$tmp/base.txt" "$tmp/base.times"; fi
    run_one "$bin" "$mesh" "$tmp/new.txt" "$tmp/new.times"
    if [ -n "$base" ] && ! cmp -s "$tmp/base.txt" "$tmp/new.txt"; then same=differ; fi
  done
  n=$(wc -l <"$tmp/new.txt")
  wall=$(awk '{print $1}' "$tmp/new.times" | median)
  mib=$(awk '{print $2 / 1024}' "$tmp/new.times" | median)
  if [ -n "$base" ]; then
    bwall=$(awk '{print $1}' "$tmp/base.times" | median)
    bmib=$(awk '{print $2 / 1024}' "$tmp/base.times" | median)
    printf '| %s | %s | %.2f | %.0f | %.2f | %.0f | %s |\n' "$(basename "$mesh")" "$n" "$bwall" "$bmib" "$wall" "$mib" "$same"
  else
    printf '| %s | %s | %.2f | %.0f |\n' "$(basename "$mesh")" "$n" "$wall" "$mib"
  fi
done
