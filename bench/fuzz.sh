#!/usr/bin/env bash
# Fuzzing (DESIGN.md section 10.5; see bench/README.md, "Fuzzing").
#
#   bench/fuzz.sh [--seconds S] [--targets scenario,samples,bag] [--jobs N]
#
# Builds the libFuzzer targets of tests/fuzz with clang-14 and AddressSanitizer in
# build/fuzz (UVMS_FUZZ=ON: the libraries they need and nothing else), then runs each for S
# seconds (default 60) from its seed corpus (tests/fuzz/corpus/TARGET; the corpus the run
# grows goes to build/fuzz/corpus/TARGET, not into the tree). Prints per target the
# executions, executions per second, corpus size and whether it crashed; a crash leaves its
# input in build/fuzz/crashes/TARGET (add it to tests/fuzz/corpus once fixed: CI runs every
# corpus file through the target, Fuzz.CorpusOf_*). Installs clang-14 and libclang-rt-14-dev
# if missing (apt-get, as root).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
seconds=60
targets="scenario,samples,bag"
jobs=2

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --targets) targets="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench/fuzz.sh: unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 1 ]] ||
  { echo "bench/fuzz.sh: --seconds must be a whole number >= 1" >&2; exit 3; }

missing=()
command -v clang++-14 >/dev/null || missing+=(clang-14)
[[ -n "$(find /usr/lib/llvm-14 -name 'libclang_rt.fuzzer-x86_64.a' 2>/dev/null | head -1)" ]] ||
  missing+=(libclang-rt-14-dev)
if (( ${#missing[@]} > 0 )); then
  if [[ $(id -u) -eq 0 ]]; then
    apt-get update -qq && apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "bench/fuzz.sh: missing ${missing[*]} (apt-get install ${missing[*]})" >&2; exit 2
  fi
fi

build="$repo/build/fuzz"
cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,fuzzer-no-link" -DCMAKE_C_FLAGS="-fsanitize=address,fuzzer-no-link" \
  -DUVMS_FUZZ=ON -DUVMS_BUILD_TESTS=OFF -DUVMS_BUILD_BENCH=OFF >"$build.configure.log" 2>&1 ||
  { echo "bench/fuzz.sh: cmake failed, see $build.configure.log" >&2; exit 1; }
IFS=, read -r -a list <<<"$targets"
cmake --build "$build" -j "$jobs" --target $(printf 'fuzz_%s ' "${list[@]}") >"$build.build.log" 2>&1 ||
  { echo "bench/fuzz.sh: build failed, see $build.build.log" >&2; tail -20 "$build.build.log" >&2; exit 1; }

printf '%-10s %12s %10s %8s %s\n' target executions exec/s corpus result
rc=0
for t in "${list[@]}"; do
  corpus="$build/corpus/$t"
  crashes="$build/crashes/$t"
  mkdir -p "$corpus" "$crashes"
  log="$build/fuzz_$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=0 "$build/bin/fuzz_$t" -max_total_time="$seconds" -timeout=10 \
    -artifact_prefix="$crashes/" -print_final_stats=1 "$corpus" "$repo/tests/fuzz/corpus/$t" >"$log" 2>&1
  status=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  size=$(find "$corpus" -type f | wc -l)
  result="no crash"
  if (( status != 0 )); then result="CRASH (exit $status): see $log and $crashes"; rc=1; fi
  printf '%-10s %12s %10s %8s %s\n' "$t" "${execs:-?}" "${rate:-?}" "$size" "$result"
done
exit $rc
