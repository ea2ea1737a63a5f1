#!/usr/bin/env bash
# Soak: the realtime grasp with the full graph for a long run (DESIGN.md section 10.5; see
# bench/README.md, "Soak").
#
#   bench/soak.sh [--duration S] [--interval S] [--bin DIR] [--out DIR] [--set KEY=VALUE ...]
#                 [--stall T:D,...] [--heaptrack S]
#
# 1. uvms-compose up grasp.yaml, clock realtime, S seconds (default 600), every process
#    (recorder, plant, observer, controller, optimiser); samples each process's RssAnon
#    (/proc/PID/status) every --interval seconds (default 5).
# 2. Prints per process: RssAnon at 1 min and at the end, and the least-squares slope after
#    the first minute (MB per minute; the DDS pools fill in the first minute, which is not a
#    leak), and the growth from the first minute to 10 s before the end (target <= 1 MB; the
#    figures a node computes as it stops are not counted).
# 3. The recording against every writer's own count (summary.json recording_check) and the
#    samples the recorder lost (target 0).
# With --stall T:D,...: the recorder is stopped (SIGSTOP) at T seconds for D seconds (D < 1 s,
#    the writers' history), as a shared machine stalls a process now and then: its writers'
#    peers keep up to a second of unacknowledged samples, so a stall shows the DDS writer
#    caches filling, and a later one whether they grow again (bench/README.md, "Soak").
# 4. With --heaptrack S: one more run of S seconds with every node under heaptrack (Debian
#    package heaptrack); prints each node's top allocation sites still live at exit.
# Writes OUT/soak.json (samples, slopes, checks). Installs heaptrack if asked and missing.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3

duration=600
interval=5
bin=""
out="$repo/build/bench-soak"
heaptrack_s=0
stalls=""
sets=()

usage() { sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --interval) interval="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --heaptrack) heaptrack_s="$2"; shift 2 ;;
    --stall) stalls="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench/soak.sh: unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
[[ "$duration" =~ ^[0-9]+$ && "$duration" -ge 70 ]] ||
  { echo "bench/soak.sh: --duration must be a whole number of seconds >= 70" >&2; exit 3; }
[[ "$interval" =~ ^[0-9]+$ && "$interval" -ge 1 ]] ||
  { echo "bench/soak.sh: --interval must be a whole number of seconds >= 1" >&2; exit 3; }
[[ "$heaptrack_s" =~ ^[0-9]+$ ]] || { echo "bench/soak.sh: --heaptrack takes seconds" >&2; exit 3; }
if [[ -z "$bin" ]]; then
  for d in "$repo/build/release/bin" "$repo/build/ci/bin"; do
    [[ -x "$d/uvms-compose" ]] && { bin="$d"; break; }
  done
fi
[[ -n "$bin" && -x "$bin/uvms-compose" ]] ||
  { echo "bench/soak.sh: no uvms-compose (build first: deploy/setup --preset release)" >&2; exit 2; }
if (( heaptrack_s > 0 )) && ! command -v heaptrack >/dev/null; then
  if [[ $(id -u) -eq 0 ]]; then
    apt-get update -qq && apt-get install -y -qq heaptrack >/dev/null
  else
    echo "bench/soak.sh: heaptrack is missing (apt-get install heaptrack)" >&2; exit 2
  fi
fi

mkdir -p "$out"
rm -f "$out/stalls.txt"
run="$out/run"
rm -rf "$run"
samples="$out/rss.tsv"
: >"$samples"
echo "bench/soak.sh: realtime grasp for ${duration} s, RssAnon every ${interval} s -> $out"
"$bin/uvms-compose" up "$repo/deploy/scenarios/grasp.yaml" --out "$run" --quiet \
  --set clock=realtime --set duration_s="$duration" --set recorder.plots=false \
  --timeout $((duration + 120)) "${sets[@]}" >"$out/compose.log" 2>&1 &
compose=$!
trap 'kill -INT $compose 2>/dev/null || true; wait $compose 2>/dev/null || true' INT TERM
t0=$(date +%s)
declare -a stall_at=() stall_for=()
if [[ -n "$stalls" ]]; then
  IFS=, read -r -a specs <<<"$stalls"
  for spec in "${specs[@]}"; do
    [[ "$spec" =~ ^([0-9]+):([0-9.]+)$ ]] || { echo "bench/soak.sh: --stall takes T:D,..., got '$spec'" >&2; exit 3; }
    stall_at+=("${BASH_REMATCH[1]}"); stall_for+=("${BASH_REMATCH[2]}")
  done
fi
next_stall=0
while kill -0 "$compose" 2>/dev/null; do
  now=$(( $(date +%s) - t0 ))
  if (( next_stall < ${#stall_at[@]} )) && (( now >= stall_at[next_stall] )); then
    rec=$(pgrep -P "$compose" -f -- "--name recorder" | head -1 || true)
    if [[ -n "$rec" ]]; then
      kill -STOP "$rec"; sleep "${stall_for[next_stall]}"; kill -CONT "$rec"
      echo "bench/soak.sh: stalled the recorder at ${now} s for ${stall_for[next_stall]} s"
      echo "$now" >>"$out/stalls.txt"
    fi
    next_stall=$((next_stall + 1))
  fi
  for pid in $(pgrep -P "$compose" || true); do
    name=$(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | sed -n 's/.*--name \([^ ]*\).*/\1/p')
    kb=$(awk '/^RssAnon:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [[ -n "$name" && -n "$kb" ]] && printf '%s\t%s\t%s\n' "$now" "$name" "$kb" >>"$samples"
  done
  if (( now % 60 < interval )); then echo "bench/soak.sh: ${now} s of ${duration}"; fi
  sleep "$interval"
done
wait "$compose" || echo "bench/soak.sh: uvms-compose exited with $? (see $out/compose.log)"

"$PY" - "$samples" "$run/summary.json" "$out/soak.json" "$duration" <<'EOF'
import json, sys
from collections import defaultdict
samples, summary_file, out, duration = sys.argv[1:5]
duration = float(duration)
rss = defaultdict(list)
for line in open(samples):
    t, name, kb = line.split('\t')
    rss[name].append((int(t), int(kb) / 1024.0))
try:
    summary = json.load(open(summary_file))
except Exception as e:
    summary = {"outcome": f"no summary: {e}"}
report = {"processes": {}, "outcome": summary.get("outcome")}
print(f"{'process':<12} {'RssAnon 1 min (MB)':>19} {'end (MB)':>9} {'growth after 1 min (MB)':>24} {'slope (MB/min)':>15}")
worst = 0.0
for name, pts in sorted(rss.items()):
    # From the first minute to the run's end: what a node allocates once, to write its
    # figures at the end (sorting its latency samples), is not growth.
    late = [(t, m) for t, m in pts if 60 <= t <= duration - 10]
    if len(late) < 2:
        continue
    n = len(late)
    mt = sum(t for t, _ in late) / n
    mm = sum(m for _, m in late) / n
    var = sum((t - mt) ** 2 for t, _ in late)
    slope = sum((t - mt) * (m - mm) for t, m in late) / var * 60 if var > 0 else 0.0
    growth = late[-1][1] - late[0][1]
    worst = max(worst, growth)
    report["processes"][name] = {"rss_1min_mb": late[0][1], "rss_end_mb": late[-1][1],
                                 "growth_after_1min_mb": growth, "slope_mb_per_min": slope,
                                 "samples": pts}
    print(f"{name:<12} {late[0][1]:>19.2f} {late[-1][1]:>9.2f} {growth:>24.3f} {slope:>15.4f}")
rec = summary.get("recording_check", {})
lost = summary.get("recorder", {}).get("lost")
report.update({"recording_check": rec, "recorder_lost": lost,
               "late_commands_share": summary.get("late_commands_share"),
               "ee_error_rms_m": summary.get("ee_error_rms_m"),
               "rejected": summary.get("rejected"),
               "growth_target_met": worst <= 1.0,
               "lossless": bool(rec.get("ok")) and lost == 0})
print(f"outcome {summary.get('outcome')}; recording check ok: {rec.get('ok')}; samples lost by "
      f"the recorder: {lost}; late commands {summary.get('late_commands_share')}; "
      f"ee RMS {summary.get('ee_error_rms_m')}")
print(f"targets: growth after 1 min <= 1 MB per process: {'met' if worst <= 1.0 else 'NOT met'} "
      f"(worst {worst:.3f} MB); 0 samples lost: {'met' if report['lossless'] else 'NOT met'}")
json.dump(report, open(out, "w"), indent=1)
EOF

if (( heaptrack_s > 0 )); then
  hrun="$out/heaptrack-run"
  rm -rf "$hrun"
  mkdir -p "$out/heaptrack"
  echo "bench/soak.sh: heaptrack run, ${heaptrack_s} s"
  # Each node under heaptrack: a wrapper folder of scripts named like the nodes, first on PATH.
  wrap="$out/heaptrack/bin"
  mkdir -p "$wrap"
  # heaptrack starts a node slowly: generous readiness and discovery timeouts.
  ready=()
  for i in 0 1 2 3 4; do ready+=(--set "processes.$i.ready_timeout_s=120"); done
  for n in uvms-plant uvms-observer uvms-controller uvms-optimizer uvms-recorder; do
    printf '#!/bin/sh\nexec heaptrack -o %s/%s "%s/%s" "$@"\n' "$out/heaptrack" "$n" "$bin" "$n" >"$wrap/$n"
    chmod +x "$wrap/$n"
  done
  cp "$bin/uvms-compose" "$wrap/uvms-compose"
  "$wrap/uvms-compose" up "$repo/deploy/scenarios/grasp.yaml" --out "$hrun" --quiet \
    --set clock=realtime --set duration_s="$heaptrack_s" --set recorder.plots=false \
    --set dds.discovery_timeout_s=60 "${ready[@]}" "${sets[@]}" >"$out/heaptrack/compose.log" 2>&1 || true
  for f in "$out"/heaptrack/*.zst "$out"/heaptrack/*.gz; do
    [[ -f "$f" ]] || continue
    echo "== $(basename "$f"): leaked (live at exit)"
    heaptrack_print -f "$f" -l 1 2>/dev/null | sed -n '/MOST MEMORY LEAKED/,/^$/p' | head -8 || true
  done
fi
