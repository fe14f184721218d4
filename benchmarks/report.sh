#!/usr/bin/env bash
# benchmarks/report.sh [--quick] [--out FILE] [--data DIR] [--build DIR] [--jobs N]
#
# The one benchmark report: builds meshsal in Release in its own build folder, then prints and
# writes as Markdown (default benchmarks/REPORT.md):
#   1. per-stage and total wall times with the peak memory, beside the paper's Table 1, for
#      psb_241_bird, psb_181_hand, psb_361_vase, psb_1_human, psb_281_armadillo (bench_stages, one
#      process per mesh, medians of several runs), and the whole job as a process (bench_job.sh);
#   2. the scaling series igea 134 K and igea Loop-subdivided once (~0.5 M) and twice (~2 M)
#      (make_meshes loop), with the growth exponent of each stage (log-log slope), and the whole
#      job on them as a process;
#   3. both Markov passes at 3000 patches (bench_pipeline --markov, median of 9);
#   4. the quality table on ../shared/data/gaze (meshsal-eval --dataset): meshsal (default options,
#      the paper's sigma2 = 2/300, --background flattest, and the viewing prior in the chain:
#      --background lowest --height-weight 1), Lee 2005 and |mean curvature| (alone and with the
#      height prior mixed in, --height-prior 0.5) and the height alone (--height-prior 1), every
#      metric per mesh and the mean;
#   5. the protocol (meshsal/evaluation.h): cross-validation by mesh over the option sets of
#      benchmarks/candidates.txt, 2-fold and 7-fold on the gaze set (alone, then with the feature
#      points as the second criterion), and the feature-point table (meshsal, |H|, Lee 2005).
# --protocol-only: section 5 alone (~10 minutes; with --quick: 3 gaze meshes, 2 and 3 folds).
# --quick: one run per mesh, the scaling series without the 2 M mesh, the quality tables on three
# gaze meshes: a few minutes. The full report takes ~30-40 minutes on 2 cores.
# Section 3 (both Markov passes at 3000 patches) is the same in both modes.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
quick=0
out="$here/REPORT.md"
data="$root/../shared/data"
build="$root/build-report"
jobs=2
protocol_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --out) out="$2"; shift ;;
    --data) data="$2"; shift ;;
    --build) build="$2"; shift ;;
    --jobs) jobs="$2"; shift ;;
    --protocol-only) protocol_only=1 ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
    *) echo "report.sh: unknown argument $1 (see --help)" >&2; exit 64 ;;
  esac
  shift
done
[ -d "$data/meshes" ] || { echo "report.sh: $data/meshes not found (use --data)" >&2; exit 66; }

if [ $quick = 1 ]; then runs_small=1; runs_big=1; sizes="0 1"; only="--only bunny,fandisk,vase"
else runs_small=5; runs_big=3; sizes="0 1 2"; only=""; fi

echo "report.sh: building in $build (Release)" >&2
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMESHSAL_BUILD_TESTS=OFF >/dev/null
targets="bench_stages bench_pipeline make_meshes meshsal-eval meshsal-all"
[ $protocol_only = 1 ] && targets="meshsal-eval"
# shellcheck disable=SC2086
cmake --build "$build" -j"$jobs" --target $targets >/dev/null
bench="$build/benchmarks/bench_stages"
make_meshes="$build/benchmarks/make_meshes"
eval_app="$build/apps/meshsal-eval"
job_bench="$here/bench_job.sh"  # the whole job as a process (meshsal MESH out.txt)
work="$build/report-work"
mkdir -p "$work"

tmp="$(mktemp "$work/report.XXXXXX")"
trap 'rm -f "$tmp"' EXIT
emit() { printf '%s\n' "$*" | tee -a "$tmp"; }

cpu="$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: //' || echo unknown)"
emit "# meshsal benchmark report"
emit ""
emit "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores ($cpu), command: \`benchmarks/report.sh$([ $quick = 1 ] && echo ' --quick')$([ $protocol_only = 1 ] && echo ' --protocol-only')\`$([ $quick = 1 ] && echo ' (quick mode: one run each, no 2 M mesh, 3 gaze meshes)')."
emit ""

cache="$work/cache.$$"   # describe+segment shared by the meshsal runs of this report only
mkdir -p "$cache"
if [ $protocol_only = 0 ]; then
header="| mesh | vertices | describe s | segment s | saliency s | smooth s | fusion s | total s | peak MiB | lee2005 s |"
rule="|---|---|---|---|---|---|---|---|---|---|"

# ---- 1. Table 1 ---------------------------------------------------------------------------------
emit "## 1. Per-stage times beside the paper's Table 1"
emit ""
emit "Median of $runs_small run(s), default options, one process per mesh (peak = resident maximum of"
emit "that process). Paper: Intel i7-4790K 4 GHz; its \"seeds + saliency\" are our saliency stage,"
emit "its refinement our smooth stage."
emit ""
emit "$header"
emit "$rule"
for m in psb_241_bird psb_181_hand psb_361_vase psb_1_human psb_281_armadillo; do
  echo "report.sh: timing $m" >&2
  # only the table row (CHOLMOD prints its warnings on stdout); a failed run prints a "failed" row
  emit "$("$bench" "$data/meshes/$m.off" --runs $runs_small --label "$m" | grep '^|' || true)"
done
emit ""
emit "The paper's Table 1 (seconds):"
emit ""
emit "| model | vertices | descriptor | over-segmentation | seeds | saliency | refinement | total |"
emit "|---|---|---|---|---|---|---|---|"
emit "| Bird | 2 K | 10.3 | 1.6 | 0.08 | 0.004 | 0.003 | 11.99 |"
emit "| Hand | 7 K | 12.5 | 5.2 | 0.38 | 0.034 | 0.040 | 18.15 |"
emit "| Vase | 15 K | 25.2 | 20.6 | 1.2 | 0.151 | 0.160 | 47.31 |"
emit "| Human | 15 K | 34.1 | 15.7 | 1.4 | 0.17 | 0.17 | 51.54 |"
emit "| Gargoyle (our armadillo, 25 K) | 25 K | 50.8 | 50.6 | 3.1 | 0.62 | 0.66 | 105.78 |"
emit ""
emit "The whole job as a user runs it, \`meshsal MESH out.txt\` as a process (\`benchmarks/bench_job.sh\`,"
emit "median of $runs_small run(s)): the stages above plus reading and writing, with the Ncut run on a"
emit "thread of its own beside describe and the fusion's geometric cues (docs/cli.md), which the"
emit "per-stage table, the stages one after the other, does not show."
emit ""
files=()
for m in psb_241_bird psb_181_hand psb_361_vase psb_1_human psb_281_armadillo; do files+=("$data/meshes/$m.off"); done
echo "report.sh: timing the whole job" >&2
"$job_bench" --runs $runs_small --bin "$build/apps/meshsal" "${files[@]}" | while IFS= read -r l; do emit "$l"; done
emit ""

# ---- 2. scaling ---------------------------------------------------------------------------------
emit "## 2. Scaling: igea and its Loop subdivisions"
emit ""
emit "Median of $runs_big run(s) each (Lee 2005: one run on the subdivided meshes, its cost grows as n²)."
emit "Growth exponent k of each stage, time ~ n^k: the slope of"
emit "log time against log vertices between consecutive sizes and fitted over all sizes."
emit ""
# one series: $1 = extra bench_stages flags, $2 = a label suffix
scaling_series() {
emit "$header"
emit "$rule"
rows=()
for s in $sizes; do
  if [ "$s" = 0 ]; then f="$data/meshes/igea.off"; label="igea$2"
  else
    f="$work/igea_loop$s.off"; label="igea, Loop x$s$2"
    if [ ! -s "$f" ]; then
      echo "report.sh: making $f" >&2
      "$make_meshes" loop "$data/meshes/igea.off" "$f" "$s" 2>/dev/null
    fi
  fi
  echo "report.sh: timing $label" >&2
  local lee_runs=$([ "$s" = 0 ] && echo $runs_big || echo 1)
  [ -n "$1" ] && lee_runs=0
  # shellcheck disable=SC2086
  row="$("$bench" "$f" --runs $runs_big --lee-runs $lee_runs --label "$label" $1 | grep '^|' || true)"
  rows+=("$row")
  emit "$row"
done
emit ""
emit "| growth exponent$2 | describe | segment | saliency | smooth | fusion | total | lee2005 |"
emit "|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}" | awk -F'|' '
  { n[NR] = $3 + 0; for (c = 4; c <= 9; ++c) t[NR, c] = $c + 0; t[NR, 11] = $11 + 0; lab[NR] = $2 }
  function slope(a, b, c) { return (t[a,c] > 0 && t[b,c] > 0) ? sprintf("%.2f", log(t[b,c] / t[a,c]) / log(n[b] / n[a])) : "-" }
  END {
    cols = "4 5 6 7 8 9 11"; split(cols, cs, " ")
    for (i = 2; i <= NR; ++i) {
      line = "| " lab[i-1] " -> " lab[i] " |"
      for (k = 1; k <= 7; ++k) line = line " " slope(i-1, i, cs[k]) " |"
      print line
    }
    if (NR > 2) {
      line = "| fit over all sizes |"
      for (k = 1; k <= 7; ++k) {
        c = cs[k]; sx = sy = sxx = sxy = 0; m = 0
        for (i = 1; i <= NR; ++i) if (t[i,c] > 0) { x = log(n[i]); y = log(t[i,c]); sx += x; sy += y; sxx += x*x; sxy += x*y; ++m }
        line = line ((m > 1) ? sprintf(" %.2f |", (m*sxy - sx*sy) / (m*sxx - sx*sx)) : " - |")
      }
      print line
    }
  }' | while IFS= read -r l; do emit "$l"; done
emit ""
}
scaling_series "" ""
emit "The whole job as a process (\`benchmarks/bench_job.sh\`, median of $runs_big run(s); the Ncut beside"
emit "describe, as above):"
emit ""
files=("$data/meshes/igea.off")
for s in $sizes; do [ "$s" = 0 ] || files+=("$work/igea_loop$s.off"); done
echo "report.sh: timing the whole job on the series" >&2
"$job_bench" --runs $runs_big --bin "$build/apps/meshsal" "${files[@]}" | while IFS= read -r l; do emit "$l"; done
emit ""
emit "The same series with descriptor sharing (\`--share-spacing 1\`, describe.h; opt-in: the default"
emit "is every vertex its own descriptor). It changes the map on dense meshes (docs/method.md, describe:"
emit "the figures of that change); Lee 2005 is not run again."
emit ""
scaling_series "--share-spacing 1" " (share 1)"

# ---- 3. Markov passes ---------------------------------------------------------------------------
emit "## 3. Both Markov passes at 3000 patches"
emit ""
emit "\`bench_pipeline --markov\` on psb_361_vase (3000 patches), median of 9: the descriptor graph, both"
emit "absorbing-chain passes (seed selection between them included), and the two together. Paper: 0.31 s"
emit "for its seeds + saliency columns at 15 K vertices; target 0.1 s."
emit ""
echo "report.sh: timing the Markov passes" >&2
while IFS= read -r l; do emit "$l"; done < <("$build/benchmarks/bench_pipeline" "$data/meshes" --markov | awk '/^Markov passes/ { f = 1 } f && /^[|]/')
emit ""

# ---- 4. quality ---------------------------------------------------------------------------------
emit "## 4. Agreement with human gaze (../shared/data/gaze)"
emit ""
emit "\`meshsal-eval --dataset ../shared/data/gaze --method M $only\` (docs/evaluation.md explains the"
emit "metrics, the study of sigma2 and which stage loses the signal). LCC area = area-weighted LCC;"
emit "KLD: lower is better; \"failed\": the map could not be computed (solver error). \"curvature"
emit "--height-prior 1\" is the height along +y alone (the viewing prior, meshsal/prior.h). Every row"
emit "is in sample, and the first (meshsal, the default: the fusion) most of all: its weights were"
emit "fitted on these 14 meshes. Its cross-validated figures are in §5; the \"--preset paper\" rows are"
emit "the paper's chain without the fusion."
emit ""
summary=()
for cfg in "meshsal|" "meshsal|--preset paper" "meshsal|--preset paper --sigma2 0.006667" \
           "meshsal|--preset paper --background flattest" \
           "meshsal|--preset paper --background lowest --height-weight 1" "lee2005|" "curvature|" \
           "lee2005|--height-prior 0.5" "curvature|--height-prior 0.5" "curvature|--height-prior 1"; do
  method="${cfg%%|*}"; extra="${cfg#*|}"
  echo "report.sh: scoring $method $extra" >&2
  # shellcheck disable=SC2086
  "$eval_app" --dataset "$data/gaze" --method "$method" $extra $only --quiet --cache "$cache" \
    --csv "$work/quality.csv" > "$work/quality.md"
  emit "### $method $extra"
  emit ""
  while IFS= read -r l; do emit "$l"; done < <(tail -n +3 "$work/quality.md")
  summary+=("| $method $extra | $(grep '^mean' "$work/quality.csv" | cut -d, -f3- | sed 's/,/ | /g') |")
done
emit "### Means"
emit ""
emit "| method | LCC | LCC area | AUC | NSS | KLD |"
emit "|---|---|---|---|---|---|"
for l in "${summary[@]}"; do emit "$l"; done
emit ""
fi  # protocol_only

# ---- 5. the protocol ----------------------------------------------------------------------------
emit "## 5. The protocol: cross-validation by mesh, and feature points"
emit ""
emit "\`meshsal-eval --dataset ../shared/data/gaze --folds K --candidates benchmarks/candidates.txt"
emit "[--featurepoints ../shared/data/featurepoints --meshes ../shared/data/meshes] $only\`: meshes sorted by"
emit "name, mesh i in fold i mod K; each fold's set is chosen on the other folds' meshes by mean LCC"
emit "(mean AUC breaks a tie); with the feature points, only among the sets whose mean feature-point"
emit "percentile on the training feature-point meshes is within 0.05 of the best (docs/evaluation.md)."
emit ""
if [ $quick = 1 ]; then fold_list="2 3"; else fold_list="2 7"; fi
ridges=14,42,70,100,140,200,400  # the protrusions' further ridge, chosen among these (fusion.h)
for k in $fold_list; do
  echo "report.sh: the fusion's cross-validation, $k folds" >&2
  emit "### The default map (the fusion), $k folds: the ridge chosen and the weights refitted on the other folds"
  emit ""
  emit "\`meshsal-eval --dataset ../shared/data/gaze --train-fusion W --train-without spread_curvature"
  emit "--cue-ridge protrusion=70,coarse_protrusion=70 --choose-cue-ridge $ridges --featurepoints"
  emit "../shared/data/featurepoints --meshes ../shared/data/meshes --folds $k\` (meshsal/fusion.h; the"
  emit "weights built in are this command's fit on every mesh: the spread_curvature cue held at 0, the"
  emit "protrusions' further ridge chosen by a 7-fold inner cross-validation among $ridges, the largest"
  emit "held-out gaze LCC among the values whose held-out feature-point percentile is within 0.05 of the"
  emit "best, Lee 2005's included. Within each fold the same choice is made on the training meshes"
  emit "alone, so these are the only figures of the default map that count here)."
  emit ""
  # shellcheck disable=SC2086
  while IFS= read -r l; do emit "$l"; done < <("$eval_app" --dataset "$data/gaze" --folds "$k" \
    --train-fusion "$cache/weights-$k.txt" --train-without spread_curvature \
    --cue-ridge protrusion=70,coarse_protrusion=70 --choose-cue-ridge "$ridges" \
    --featurepoints "$data/featurepoints" --meshes "$data/meshes" $only --quiet --cache "$cache")
  echo "report.sh: the fusion's cross-validation, $k folds, --preset gaze's weights" >&2
  emit ""
  emit "### --preset gaze (the same cues, the protrusions' weights fitted freely), $k folds"
  emit ""
  # shellcheck disable=SC2086
  while IFS= read -r l; do emit "$l"; done < <("$eval_app" --dataset "$data/gaze" --folds "$k" \
    --train-fusion "$cache/weights-gaze-$k.txt" --train-without spread_curvature $only --quiet --cache "$cache")
done
for k in $fold_list; do
  for fp in "" "--featurepoints $data/featurepoints --meshes $data/meshes"; do
    echo "report.sh: cross-validation, $k folds ${fp:+with feature points}" >&2
    emit "### $k folds$([ -n "$fp" ] && echo ', feature points as the second criterion')"
    emit ""
    # shellcheck disable=SC2086
    while IFS= read -r l; do emit "$l"; done < <("$eval_app" --dataset "$data/gaze" --folds "$k" \
      --candidates "$here/candidates.txt" $fp $only --quiet --cache "$cache")
  done
done
emit "### Feature points (../shared/data/featurepoints, 11 PSB meshes)"
emit ""
emit "The default map's weights were fitted on the gaze meshes only; these meshes entered only the"
emit "choice of the protrusions' further ridge (its eligibility), so the held-out figure of the default"
emit "is the one of its cross-validation above (each feature-point mesh scored with the ridge and the"
emit "weights of the fold that held it out); the rows below are the built-in maps."
emit ""
for m in "--method meshsal" "--preset gaze" "--preset paper" "--method curvature" "--method lee2005"; do
  echo "report.sh: feature points, $m" >&2
  emit "#### \`$m\`$([ "$m" = "--method meshsal" ] && echo ' (the default: the fusion)')"
  emit ""
  # shellcheck disable=SC2086
  while IFS= read -r l; do emit "$l"; done < <("$eval_app" --featurepoints "$data/featurepoints" \
    --meshes "$data/meshes" $m --quiet --cache "$cache" | tail -n +3)
done

rm -rf "$cache"
mv "$tmp" "$out"
trap - EXIT
echo "report.sh: wrote $out" >&2
