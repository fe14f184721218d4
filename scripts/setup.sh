#!/usr/bin/env bash
# Installs what meshsal needs (Debian 12 packages, only those missing), configures and builds.
#   scripts/setup.sh                  install + Release build in build/
#   scripts/setup.sh --test           ... then run the whole test suite (ctest)
#   scripts/setup.sh --sanitize       AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/)
#   scripts/setup.sh --build-dir DIR  another build folder
#   scripts/setup.sh --fuzz           only install, the fuzzers' clang-14 toolchain too (scripts/fuzz.sh
#                                     builds and runs them)
# Warnings are errors when MESHSAL_WERROR=ON (CI sets it).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

build_dir=build
run_tests=0
sanitize=0
fuzz=0
while [ $# -gt 0 ]; do
  case "$1" in
    --test) run_tests=1 ;;
    --sanitize) sanitize=1 ;;
    --fuzz) fuzz=1 ;;
    --build-dir) build_dir="$2"; shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option $1" >&2; exit 64 ;;
  esac
  shift
done
if [ "$sanitize" = 1 ] && [ "$build_dir" = build ]; then build_dir=build-asan; fi

packages=(cmake make g++ libopenmesh-dev libeigen3-dev libsuitesparse-dev libcli11-dev catch2
          libspectra-dev libpng-dev)
# the Python package (python/, docs/python.md) and its tests, for Debian's /usr/bin/python3
packages+=(python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest)
# the dataset workflow (workflows/Snakefile) and its tests
packages+=(snakemake)
# libFuzzer, the sanitizer runtimes and OpenMP for clang
[ "$fuzz" = 0 ] || packages+=(clang-14 libclang-rt-14-dev libomp-14-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup.sh: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
[ "$fuzz" = 0 ] || exit 0

config=(-DCMAKE_BUILD_TYPE=Release -DMESHSAL_WERROR="${MESHSAL_WERROR:-OFF}")
if [ "$sanitize" = 1 ]; then
  # -O1 -g1: quick to build, fast enough to run the whole suite, line numbers in reports
  config=(-DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" -DMESHSAL_SANITIZE=address,undefined
          -DMESHSAL_BUILD_BENCHMARKS=OFF -DMESHSAL_BUILD_PYTHON=OFF -DMESHSAL_WERROR="${MESHSAL_WERROR:-OFF}")
fi
cmake -S . -B "$build_dir" "${config[@]}" >&2
cmake --build "$build_dir" -j "$(nproc)" >&2

if [ "$run_tests" = 1 ]; then
  if [ "$sanitize" = 1 ]; then
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  fi
  ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
fi
