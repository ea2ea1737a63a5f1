#!/usr/bin/env bash
# Round-trip latency of a uvms/state-sized sample between two processes over loopback:
# the dds/ layer on Fast DDS (layer) and on Cyclone DDS (layer-cyclone), the same ping-pong
# straight on Fast DDS (raw) and on the Cyclone C API (raw-cyclone), and Cyclone DDS's ddsperf
# ping/pong, interleaved K times. Every Cyclone participant takes deploy/qos/cyclonedds.xml.
# See bench/README.md.
#
#   bench/dds_roundtrip.sh [--count N] [--alternations K] [--out DIR] [--bin DIR]
#                          [--rate-hz R] [--warmup W] [--diagnostics]
#
# --diagnostics adds a pair per alternation that shows the cost of a thread hand-off:
# raw-thread (the raw binary, pong replying from a thread woken by a condition variable, the
# path of a node that waits on a reader instead of answering in its callback).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3

count=10000
alternations=5
rate=1000
warmup=200
out="$repo/build/bench-roundtrip"
bin=""
diagnostics=0
profiles="$repo/deploy/qos/fastdds_profiles.xml"
cyclone_config="$repo/deploy/qos/cyclonedds.xml"

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --count) count="$2"; shift 2 ;;
    --alternations) alternations="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --rate-hz) rate="$2"; shift 2 ;;
    --warmup) warmup="$2"; shift 2 ;;
    --profiles) profiles="$2"; shift 2 ;;
    --diagnostics) diagnostics=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done

# --- binaries ------------------------------------------------------------------------------
has_bins() { [[ -x "$1/uvms-bench-roundtrip" && -x "$1/uvms-bench-roundtrip-raw" &&
               -x "$1/uvms-bench-roundtrip-raw-cyclone" ]]; }
build_type() { sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$1/../CMakeCache.txt" 2>/dev/null; }
optimised() {  # Release or RelWithDebInfo, no sanitizers
  local t; t="$(build_type "$1")"
  [[ "$t" == Release || "$t" == RelWithDebInfo ]] &&
    ! grep -q '^UVMS_SANITIZE:BOOL=ON' "$1/../CMakeCache.txt" 2>/dev/null
}
if [[ -z "$bin" ]]; then
  if has_bins "$repo/build/release/bin"; then
    bin="$repo/build/release/bin"
  else
    # the most recently built build/*/bin holding both binaries, optimised builds first
    mapfile -t cands < <(ls -1t "$repo"/build/*/bin/uvms-bench-roundtrip 2>/dev/null || true)
    for c in "${cands[@]}"; do
      if has_bins "${c%/*}" && optimised "${c%/*}"; then bin="${c%/*}"; break; fi
    done
    if [[ -z "$bin" ]]; then
      for c in "${cands[@]}"; do
        if has_bins "${c%/*}"; then bin="${c%/*}"; break; fi
      done
    fi
  fi
fi
if [[ -z "$bin" ]] || ! has_bins "$bin"; then
  echo "cannot find uvms-bench-roundtrip{,-raw,-raw-cyclone}: build them or pass --bin DIR" >&2
  exit 2
fi
command -v ddsperf >/dev/null || { echo "ddsperf (cyclonedds-tools) not found" >&2; exit 2; }
[[ -f "$profiles" ]] || { echo "no profiles file $profiles" >&2; exit 2; }

mkdir -p "$out"
size="$("$bin/uvms-bench-roundtrip" --print-size)"

# ddsperf takes the nodes' Cyclone configuration (loopback only, unicast discovery); the
# layer and raw-cyclone binaries pass the same file to dds_create_domain themselves.
unset CYCLONEDDS_URI
ddsperf_uri="file://$cyclone_config"

# Private domain per pair: 200..230, starting at a random offset and advancing every pair, so
# consecutive pairs (and consecutive runs, most likely) never share a domain.
domain_offset=$((RANDOM % 31))
pair_no=0
next_domain() { domain=$((200 + (domain_offset + pair_no) % 31)); pair_no=$((pair_no + 1)); }

measure_s=$(( (count + rate - 1) / rate ))
pair_timeout=$(( (warmup + count) / rate + 60 ))

# run_pair NAME DIR: runs pong in the background, ping in the foreground.
run_pair() {
  local name="$1" dir="$2" pong_pid rc=0
  next_domain
  local json="$dir/$name.json" log="$dir/$name.log"
  : >"$log"
  case "$name" in
    layer|layer-cyclone|raw|raw-thread|raw-cyclone)
      local exe="$bin/uvms-bench-roundtrip" extra=()
      case "$name" in
        layer-cyclone) extra=(--vendor cyclonedds) ;;
        raw) exe="$bin/uvms-bench-roundtrip-raw" ;;
        raw-thread) exe="$bin/uvms-bench-roundtrip-raw"; extra=(--reply-in thread) ;;
        raw-cyclone) exe="$bin/uvms-bench-roundtrip-raw-cyclone" ;;
      esac
      timeout "$pair_timeout" "$exe" --role pong --domain "$domain" --profiles "$profiles" \
        --cyclone-config "$cyclone_config" "${extra[@]}" >>"$log.pong" 2>&1 &
      pong_pid=$!
      timeout "$pair_timeout" "$exe" --role ping --domain "$domain" --profiles "$profiles" \
        --cyclone-config "$cyclone_config" "${extra[@]}" \
        --count "$count" --rate-hz "$rate" --warmup "$warmup" --json "$json" >>"$log" 2>&1 || rc=$?
      wait "$pong_pid" || true
      ;;
    ddsperf)
      # ddsperf prints statistics once a second; the first second (discovery, warm-up) is
      # dropped when aggregating and whole windows are kept until $count round trips are
      # covered, so run two seconds longer than the measurement.
      CYCLONEDDS_URI="$ddsperf_uri" ddsperf -i "$domain" -D $((measure_s + 6)) pong \
        >"$log.pong" 2>&1 &
      pong_pid=$!
      sleep 0.3
      CYCLONEDDS_URI="$ddsperf_uri" ddsperf -i "$domain" -D $((measure_s + 2)) ping "${rate}Hz" \
        size "$size" >"$log" 2>&1 || rc=$?
      kill "$pong_pid" 2>/dev/null || true
      wait "$pong_pid" 2>/dev/null || true
      "$PY" - "$log" "$json" "$domain" "$rate" "$size" "$count" <<'EOF'
import json, re, statistics, sys
log, out, domain, rate, size, count = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
unit = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
num = r"([0-9.]+)(ns|us|ms|s)"
pat = re.compile(r"\]\s+([0-9.]+)\s+\S+ size (\d+) mean " + num + r" min " + num +
                 r" 50% " + num + r" 90% " + num + r" 99% " + num + r" max " + num + r" cnt (\d+)")
win = []
for line in open(log):
    m = pat.search(line)
    if not m:
        continue
    g = m.groups()
    v = lambda i: float(g[i]) * unit[g[i + 1]]
    win.append(dict(t=float(g[0]), mean=v(2), min=v(4), p50=v(6), p90=v(8), p99=v(10), max=v(12), cnt=int(g[14])))
meas = []
for w in win[1:]:  # drop the first one-second window (discovery, warm-up)
    if sum(x["cnt"] for x in meas) >= count:
        break
    meas.append(w)
def wmedian(pairs):
    pairs = sorted(pairs); tot = sum(c for _, c in pairs); acc = 0
    for x, c in pairs:
        acc += c
        if acc * 2 >= tot:
            return x
    return float("nan")
n = sum(w["cnt"] for w in meas)
res = dict(impl="ddsperf", role="ping", domain=domain, rate_hz=rate, sample_bytes=size,
           windows=len(meas), received=n,
           aggregation="whole per-second ddsperf windows after the first, until count is covered: p50 = count-weighted median of window p50s, "
                       "p99 = count-weighted mean of window p99s, max = max of window maxima, mean = weighted mean")
if n:
    res.update(min_us=min(w["min"] for w in meas),
               p50_us=wmedian([(w["p50"], w["cnt"]) for w in meas]),
               p90_us=sum(w["p90"] * w["cnt"] for w in meas) / n,
               p99_us=sum(w["p99"] * w["cnt"] for w in meas) / n,
               max_us=max(w["max"] for w in meas),
               mean_us=sum(w["mean"] * w["cnt"] for w in meas) / n)
json.dump(res, open(out, "w"), indent=2)
print("ddsperf: %d round trips in %d windows of %d-byte samples at %.0f Hz: p50 %.1f us  p99 %.1f us  max %.1f us"
      % (n, len(meas), size, rate, res.get("p50_us", float("nan")), res.get("p99_us", float("nan")),
         res.get("max_us", float("nan"))))
EOF
      ;;
  esac
  if [[ $rc -ne 0 ]]; then
    echo "  $name (domain $domain): ping exited with $rc; see $log" >&2
  fi
  if [[ "$name" != ddsperf ]]; then tail -n 1 "$log" | sed "s/^[a-z-]*:/$name:/"; fi
}

pairs=(layer raw layer-cyclone raw-cyclone ddsperf)
if [[ $diagnostics -eq 1 ]]; then
  pairs+=(raw-thread)
fi

echo "round trip: $count x ${size}-byte uvms::State at ${rate} Hz, warm-up $warmup, $alternations alternations"
echo "binaries: $bin ($(build_type "$bin" || true) build)"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
for ((k = 1; k <= alternations; k++)); do
  dir="$out/alt$k"
  mkdir -p "$dir"
  rm -f "$dir"/*.json "$dir"/*.log "$dir"/*.pong
  echo "--- alternation $k/$alternations"
  for name in "${pairs[@]}"; do run_pair "$name" "$dir"; done
done

"$PY" - "$out" "$alternations" "$count" "$rate" "$size" "${pairs[@]}" <<'EOF'
import json, math, os, statistics, sys
out, K, count, rate, size = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
names = sys.argv[6:]
runs = []
for k in range(1, K + 1):
    r = {}
    for n in names:
        p = os.path.join(out, "alt%d" % k, n + ".json")
        try:
            r[n] = json.load(open(p))
        except (OSError, ValueError):
            r[n] = {}
    runs.append(r)

def val(d, key):
    x = d.get(key)
    return float("nan") if x is None else float(x)

def ratio(a, b):
    return a / b if b and not math.isnan(a) and not math.isnan(b) else float("nan")

def med(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return statistics.median(xs) if xs else float("nan")

print()
for k, r in enumerate(runs, 1):
    print("alternation %d" % k)
    print("  %-14s %9s %9s %9s %9s %9s %6s" % ("impl", "p50 us", "p99 us", "max us", "mean us", "n", "lost"))
    for n in names:
        d = r[n]
        print("  %-14s %9.1f %9.1f %9.1f %9.1f %9d %6s" % (n, val(d, "p50_us"), val(d, "p99_us"),
              val(d, "max_us"), val(d, "mean_us"), int(d.get("received", 0)), d.get("lost", "-")))
    print("  layer/raw p50 = %.3f, layer-cyclone/raw-cyclone p50 = %.3f"
          % (ratio(val(r["layer"], "p50_us"), val(r["raw"], "p50_us")),
             ratio(val(r["layer-cyclone"], "p50_us"), val(r["raw-cyclone"], "p50_us"))))

summary = {}
for n in names:
    summary[n] = {q: med([val(r[n], q) for r in runs]) for q in ("p50_us", "p99_us", "max_us", "mean_us")}
def ratios_of(a, b):
    rs = [ratio(val(r[a], "p50_us"), val(r[b], "p50_us")) for r in runs]
    diffs = [val(r[a], "p50_us") - val(r[b], "p50_us") for r in runs]
    gs = [x for x in rs if not math.isnan(x)]
    return rs, med(rs), ([min(gs), max(gs)] if gs else [float("nan")] * 2), med(diffs)
ratios, ratio_med, spread, diff_med = ratios_of("layer", "raw")
cratios, cratio_med, cspread, cdiff_med = ratios_of("layer-cyclone", "raw-cyclone")
extra = {}
for a, b in (("raw-thread", "raw"), ("layer", "raw-thread")):
    if a in names and b in names:
        rs = [ratio(val(r[a], "p50_us"), val(r[b], "p50_us")) for r in runs]
        gs = [x for x in rs if not math.isnan(x)]
        extra["%s/%s" % (a, b)] = dict(per_alternation=rs, median=med(rs),
                                       min=min(gs) if gs else None, max=max(gs) if gs else None)
# The target (issue 15): layer / raw vendor API <= 1.1 at p50, or at most 10 us more.
def meets(r, d):
    return (not math.isnan(r) and r <= 1.10) or (not math.isnan(d) and d <= 10.0)
met = meets(ratio_med, diff_med)
cmet = meets(cratio_med, cdiff_med)

print()
print("summary: median over %d alternations (%d round trips each, %d-byte sample, %.0f Hz)" % (K, count, size, rate))
print("  %-14s %9s %9s %9s %9s" % ("impl", "p50 us", "p99 us", "max us", "mean us"))
for n in names:
    s = summary[n]
    print("  %-14s %9.1f %9.1f %9.1f %9.1f" % (n, s["p50_us"], s["p99_us"], s["max_us"], s["mean_us"]))
print("  layer/raw at p50 per alternation: " + " ".join("%.3f" % x for x in ratios))
print("  layer/raw at p50: median %.3f, spread %.3f..%.3f, median difference %+.1f us"
      % (ratio_med, spread[0], spread[1], diff_med))
print("  layer-cyclone/raw-cyclone at p50 per alternation: " + " ".join("%.3f" % x for x in cratios))
print("  layer-cyclone/raw-cyclone at p50: median %.3f, spread %.3f..%.3f, median difference %+.1f us"
      % (cratio_med, cspread[0], cspread[1], cdiff_med))
print("  raw-cyclone/raw at p50: median %.3f (the vendors side by side)"
      % med([ratio(val(r["raw-cyclone"], "p50_us"), val(r["raw"], "p50_us")) for r in runs]))
for key, e in extra.items():
    print("  %s at p50: median %.3f, spread %.3f..%.3f" % (key, e["median"], e["min"] or float("nan"), e["max"] or float("nan")))
print("  target (layer <= 1.1 x its raw vendor API at p50, or <= +10 us): Fast DDS %s, Cyclone %s"
      % ("MET" if met else "NOT MET", "MET" if cmet else "NOT MET"))

def clean(o):
    if isinstance(o, float) and math.isnan(o):
        return None
    if isinstance(o, dict):
        return {k: clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [clean(v) for v in o]
    return o

cpu = ""
for line in open("/proc/cpuinfo"):
    if line.startswith("model name"):
        cpu = line.split(":", 1)[1].strip(); break
report = dict(count=count, rate_hz=rate, sample_bytes=size, alternations=K, impls=names,
              machine=dict(nproc=os.cpu_count(), cpu=cpu),
              runs=runs, median=summary,
              ratio_layer_over_raw_p50=dict(per_alternation=ratios, median=ratio_med,
                                            min=spread[0], max=spread[1], median_diff_us=diff_med),
              ratio_layer_cyclone_over_raw_cyclone_p50=dict(per_alternation=cratios, median=cratio_med,
                                            min=cspread[0], max=cspread[1], median_diff_us=cdiff_med),
              other_ratios_p50=extra, target_ratio=1.10, target_diff_us=10.0,
              target_met=dict(fastdds=met, cyclonedds=cmet))
json.dump(clean(report), open(os.path.join(out, "roundtrip.json"), "w"), indent=2)
print("wrote " + os.path.join(out, "roundtrip.json"))
EOF
