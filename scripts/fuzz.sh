#!/usr/bin/env bash
# Fuzzes meshsal's readers (fuzz/, docs/robustness.md): builds the libFuzzer targets with clang-14,
# ASan and UBSan in build-fuzz/, makes their seed corpora and runs each for a bounded time. Every
# crash, timeout, out-of-memory or leak is saved into tests/fuzz-cases/<format>/, which
# tests/test_fuzz_cases.cpp replays.
#   scripts/fuzz.sh                          every target, 30 s each
#   scripts/fuzz.sh --seconds 3600 --only fuzz_om
#   --seconds N      fuzzing time per target (default 30)
#   --runs N         a number of inputs per target instead of a time
#   --only T...      these targets: fuzz_obj fuzz_off fuzz_ply fuzz_stl fuzz_om fuzz_om_stages
#   --keep-going     go on after a finding (libFuzzer's fork mode) and save every distinct one
#   --with-cases     seed with tests/fuzz-cases/<format>/ too (only once they all read: libFuzzer
#                    stops at a seed that crashes, except with --keep-going)
#   --build-dir DIR  the build folder (default build-fuzz)
#   --apps DIR       meshsal-describe ... -smooth of a build, for .om seeds as the stages write them
#                    (default build/apps when present; fuzz/seeds/om/ is used in any case)
#   --no-build       run the targets as they are built
#   --jobs N         build jobs (default: the number of cores)
# Exit status: 0 when no target found anything, 1 when one found a crash, timeout, OOM or leak,
# 2 when the build or a run failed otherwise, 64 on a usage error.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD

all_targets=(fuzz_obj fuzz_off fuzz_ply fuzz_stl fuzz_om fuzz_om_stages)
seconds=30
runs=""
targets=()
keep_going=0
with_cases=0
build=build-fuzz
apps=""
[ -x build/apps/meshsal-describe ] && apps=build/apps
do_build=1
jobs=$(nproc)
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; runs=""; shift ;;
    --runs) runs="$2"; shift ;;
    --only)
      shift
      while [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; do targets+=("$1"); shift; done
      continue ;;
    --keep-going) keep_going=1 ;;
    --with-cases) with_cases=1 ;;
    --build-dir) build="$2"; shift ;;
    --apps) apps="$2"; shift ;;
    --no-build) do_build=0 ;;
    --jobs) jobs="$2"; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 64 ;;
  esac
  shift
done
[ ${#targets[@]} -gt 0 ] || targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
  case " ${all_targets[*]} " in *" $t "*) ;; *) echo "fuzz.sh: no target $t (${all_targets[*]})" >&2; exit 64 ;; esac
done
for n in "$seconds" "${runs:-1}" "$jobs"; do
  case "$n" in ''|*[!0-9]*) echo "fuzz.sh: '$n' is not a whole number" >&2; exit 64 ;; esac
done
format_of() { case "$1" in fuzz_om_stages) echo om ;; *) echo "${1#fuzz_}" ;; esac; }

# ---- build -------------------------------------------------------------------------------------
if [ "$do_build" = 1 ]; then
  # the project's packages and Debian's clang-14 with its libFuzzer and sanitizer runtimes
  scripts/setup.sh --fuzz || exit 2
  config=(-DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1"
          -DMESHSAL_SANITIZE=address,undefined -DMESHSAL_BUILD_FUZZERS=ON
          -DMESHSAL_BUILD_APPS=OFF -DMESHSAL_BUILD_TESTS=OFF -DMESHSAL_BUILD_BENCHMARKS=OFF
          -DMESHSAL_WERROR="${MESHSAL_WERROR:-OFF}")
  if [ -z "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ] && command -v ccache >/dev/null; then
    config+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  fi
  t0=$(date +%s)
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" "${config[@]}" >&2 || exit 2
  cmake --build "$build" --target fuzzers -j "$jobs" >&2 || exit 2
  echo "fuzz.sh: built the fuzzers in $(( $(date +%s) - t0 )) s" >&2
fi
for t in "${targets[@]}"; do
  [ -x "$build/fuzz/$t" ] || { echo "fuzz.sh: $build/fuzz/$t is not built" >&2; exit 2; }
done

# ---- corpora -----------------------------------------------------------------------------------
# Seeds are made afresh (fuzz/make_seeds.py + the committed fuzz/seeds/); each target's working
# corpus ($build/fuzz-corpus/<target>/) is kept between runs and grows with what libFuzzer finds.
py=/usr/bin/python3
[ -x "$py" ] || py=python3
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
"$py" fuzz/make_seeds.py "$seeds" ${apps:+--apps "$apps"} >&2 || exit 2
for d in fuzz/seeds/*/; do
  [ -d "$d" ] || continue
  mkdir -p "$seeds/$(basename "$d")"
  cp "$d"* "$seeds/$(basename "$d")/"
done

# ---- runs --------------------------------------------------------------------------------------
# -timeout=2: a valid input of at most 64 KB reads in milliseconds even under ASan; 2 s is far
#   beyond that and beyond a busy VM's noise, and a hang costs only 2 s of the budget.
# -rss_limit_mb=1024 (and libFuzzer's malloc limit, the same): reading 64 KB needs a few MB; ASan's
#   quarantine and shadow bring a run's peak to ~350 MB; a reader that trusts a header's counts
#   asks for gigabytes and is stopped at once.
# -max_len=65536: the seeds are at most ~25 KB; room to grow, while inputs stay fast to run (the
#   bugs where counts disagree with the bytes need no large file).
fuzz_flags=(-timeout=2 -rss_limit_mb=1024 -max_len=65536 -print_final_stats=1 -print_funcs=0)
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
findings="$build/fuzz-findings"
logs="$build/fuzz-logs"
mkdir -p "$logs"

# The function a report blames: its first frame outside the sanitizers, libFuzzer, libc and the
# standard library, shortened to Class_function.
blamed_frame() {
  grep -E '^ +#[0-9]+ 0x[0-9a-f]+ in ' "$1" | grep -vE '/include/c\+\+/| nptl/|sysdeps/|libc\.so' |
    sed -E 's/^ +#[0-9]+ 0x[0-9a-f]+ in //' |
    sed -E 's/\(anonymous namespace\)/anon/g' |
    grep -vE '^(__|_Unwind|_start|fuzzer::|std::|operator new|operator delete|malloc|calloc|realloc|free|abort|raise|gsignal|pthread_kill|LLVMFuzzerTestOneInput|meshsal::fuzz::|main$|main |(mem[a-z]*|str[a-z]*|bcmp)( |$))' |
    head -1 | sed -E ':a; s/<[^<>]*>//g; ta; s/\(.*//; s/ .*//' |
    awk -F'::' '{ print (NF > 1 ? $(NF-1) "_" $NF : $NF) }' |
    tr -c 'A-Za-z0-9_\n' '_' | sed -E 's/_+/_/g; s/^_//; s/_$//' | cut -c1-48
}
# What a crash report says happened.
crash_detail() {
  local r="$1" d
  if grep -q 'fuzz: read_mesh returned an inconsistent mesh' "$r"; then echo inconsistent
  elif d=$(grep -m1 -oE 'ERROR: AddressSanitizer: [A-Za-z-]+' "$r"); then
    echo "${d#ERROR: AddressSanitizer: }" | tr 'A-Z' 'a-z'
  elif grep -q 'runtime error:' "$r"; then echo ubsan
  elif grep -q "terminate called after throwing" "$r"; then echo uncaught
  elif grep -q 'Assertion `' "$r"; then echo assert
  else echo signal
  fi
}

summary=()
found_any=0
saved=()
for t in "${targets[@]}"; do
  fmt=$(format_of "$t")
  bin="$build/fuzz/$t"
  corpus="$build/fuzz-corpus/$t"
  art="$findings/$t"
  log="$logs/$t.log"
  rm -rf "$art"
  mkdir -p "$corpus" "$art"
  dirs=("$corpus" "$seeds/$fmt")
  if [ "$with_cases" = 1 ] && [ -n "$(ls -A "tests/fuzz-cases/$fmt" 2>/dev/null)" ]; then
    dirs+=("tests/fuzz-cases/$fmt")
  fi
  args=("${fuzz_flags[@]}" -dict="fuzz/$fmt.dict" -artifact_prefix="$art/")
  if [ -n "$runs" ]; then args+=(-runs="$runs"); bound=$((3600 * 24)); else
    args+=(-max_total_time="$seconds"); bound=$((seconds + 120)); fi
  [ "$keep_going" = 1 ] && args+=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  if [ -n "$runs" ]; then what="$runs runs"; else what="$seconds s"; fi
  echo "fuzz.sh: $t: $what on ${dirs[*]} (log: $log)" >&2
  rc=0
  # the outer timeout only guards against libFuzzer itself getting stuck
  timeout -k 10 "$bound" "$bin" "${args[@]}" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  if [ "$keep_going" = 1 ]; then
    last=$(grep -E '^#[0-9]+: cov:' "$log" | tail -1 || true)
    execs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$last")
    rate=$(sed -nE 's/.*exec\/s ([0-9]+).*/\1/p' <<<"$last")
  else
    execs=$(sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' "$log" | tail -1)
    rate=$(sed -nE 's/^stat::average_exec_per_sec: *([0-9]+).*/\1/p' "$log" | tail -1)
  fi
  execs=${execs:-0}
  rate=${rate:-0}

  # Each finding: re-run to read its report, name it by kind and blamed function, save it unless
  # tests/fuzz-cases/<format>/ already has the same bytes or a file of the same kind and function.
  cases="tests/fuzz-cases/$fmt"
  mkdir -p "$cases"
  n_found=0
  kinds=()
  notes=()
  for a in "$art"/crash-* "$art"/timeout-* "$art"/oom-* "$art"/leak-*; do
    [ -f "$a" ] || continue
    n_found=$((n_found + 1))
    kind=$(basename "$a"); kind=${kind%%-*}
    kinds+=("$kind")
    mkdir -p "$art/reports"
    rep="$art/reports/$(basename "$a").txt"
    timeout -k 5 60 "$bin" "${fuzz_flags[@]}" "$a" >"$rep" 2>&1 || true
    sig="$kind"
    if [ "$kind" = crash ]; then sig="crash-$(crash_detail "$rep")"; fi
    if [ "$sig" = crash-inconsistent ]; then  # our own check: name what it found
      frame=$(sed -nE 's/.*inconsistent mesh: ([^(]*).*/\1/p' "$rep" | head -1 | sed -E "s/'s//g" |
              sed -E 's/\b(a|an|the|of|to|is)\b//g' | tr -cs 'A-Za-z0-9' '_' | sed -E 's/^_//; s/_$//' | cut -c1-48)
    else
      frame=$(blamed_frame "$rep" || true)
    fi
    sig="$t-$sig-${frame:-unknown}"
    sha=$(sha1sum "$a" | cut -c1-10)
    same=""
    for c in "$cases"/*; do
      [ -f "$c" ] && cmp -s "$a" "$c" && { same=$c; break; }
    done
    if [ -n "$same" ]; then notes+=("$kind: already in $same"); continue; fi
    existing=$(ls "$cases/$sig"-*."$fmt" 2>/dev/null | head -1 || true)
    if [ -n "$existing" ]; then
      notes+=("$kind: same kind and place as $existing, not saved ($a)"); continue
    fi
    dst="$cases/$sig-$sha.$fmt"
    cp "$a" "$dst"
    saved+=("$dst")
    notes+=("$kind: saved $dst")
  done
  if [ "$n_found" -gt 0 ]; then
    found_any=1
    counts=$(printf '%s\n' "${kinds[@]}" | sort | uniq -c | awk '{ printf "%s%s %s", (NR > 1 ? ", " : ""), $1, $2 }')
    result="FOUND $counts"
  elif [ "$rc" -ne 0 ]; then
    result="FAILED (exit $rc without a finding; see $log)"
    [ "$found_any" = 1 ] || found_any=2
  else
    result="nothing found"
  fi
  summary+=("$(printf '%-15s %10s execs %7s exec/s  %s' "$t" "$execs" "$rate" "$result")")
  for n in "${notes[@]}"; do summary+=("                  $n"); done
done

echo "fuzz.sh: per target (logs in $logs, findings in $findings):" >&2
printf '  %s\n' "${summary[@]}" >&2
if [ ${#saved[@]} -gt 0 ]; then
  echo "fuzz.sh: ${#saved[@]} new file(s) in tests/fuzz-cases/ (replayed by test_fuzz_cases)" >&2
fi
exit "$found_any"
