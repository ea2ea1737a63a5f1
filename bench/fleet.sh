#!/usr/bin/env bash
# Fleets and hosts (DESIGN.md section 10.6; see bench/README.md, "Fleets and hosts").
#
#   bench/fleet.sh [--duration S] [--instances K] [--sizes 1,2,4,8] [--no-split] [--no-netem]
#                  [--bin DIR] [--out DIR] [--set KEY=VALUE ...]
#
# 1. cyclictest (rt-tests), 10 s, SCHED_FIFO 50 at 1 kHz: the machine's own floor.
# 2. The grasp with vehicles: N for each N of --sizes (default 1, 2, 4, 8) and one optimiser
#    pool of K instances (default 1), S simulated seconds (default 10), in lockstep and then in
#    realtime: real-time factor, solves per vehicle per wall second, deadline misses (every
#    node's, summed), degraded steps, the recording check.
# 3. Unless --no-split: N = 8 (the largest size) split across two network namespaces, host
#    sim (recorder, plants) and host ctl (observers, controllers, optimisers), both clocks.
#    Needs root; skipped with one line otherwise.
# 4. Unless --no-netem: realtime N = 1 split across the hosts with 0, 1 and 5 ms of delay on
#    the veth pair (tc netem): loop latency, late commands, ee RMS. Where the kernel has no
#    netem qdisc, one line says so and the table is skipped.
# Prints the tables and writes OUT/fleet.json (default build/bench-fleet).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3
duration=10
instances=1
sizes=1,2,4,8
split=1
netem=1
bin=""
out="$repo/build/bench-fleet"
sets=()
usage() { sed -n '2,/^set -euo/{/^#/p}' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --instances) instances="$2"; shift 2 ;;
    --sizes) sizes="$2"; shift 2 ;;
    --no-split) split=0; shift ;;
    --no-netem) netem=0; shift ;;
    --bin) bin="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench/fleet.sh: unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
[[ "$duration" =~ ^[0-9]+$ && "$duration" -ge 1 ]] || { echo "bench/fleet.sh: --duration takes whole seconds >= 1" >&2; exit 3; }
[[ "$instances" =~ ^[0-9]+$ ]] || { echo "bench/fleet.sh: --instances takes a count" >&2; exit 3; }
IFS=, read -r -a size_list <<<"$sizes"
for n in "${size_list[@]}"; do
  [[ "$n" =~ ^[0-9]+$ && "$n" -ge 1 && "$n" -le 16 ]] || { echo "bench/fleet.sh: --sizes takes 1..16, got '$n'" >&2; exit 3; }
done
if [[ -z "$bin" ]]; then
  "$repo/deploy/setup" --preset release >/dev/null
  bin="$repo/build/release/bin"
fi
compose="$bin/uvms-compose"
[[ -x "$compose" ]] || { echo "bench/fleet.sh: no $compose" >&2; exit 2; }
if ! command -v cyclictest >/dev/null; then
  if [[ $(id -u) -eq 0 ]]; then apt-get update -qq && apt-get install -y -qq rt-tests >/dev/null; fi
fi
rm -rf "$out"
mkdir -p "$out"
scenario="$repo/deploy/scenarios/grasp.yaml"
common=(--set duration_s="$duration" --set recorder.plots=false --set optimizer.instances="$instances" "${sets[@]}")

echo "bench/fleet.sh: cyclictest, 10 s"
if command -v cyclictest >/dev/null; then
  cyclictest -m -p 50 -i 1000 -D 10 -q -h 2000 >"$out/cyclictest.txt" 2>/dev/null || true
fi

run() { # run NAME [compose up args...]
  local name=$1; shift
  echo "bench/fleet.sh: $name"
  "$compose" up "$scenario" --out "$out/$name" --quiet --timeout 900 "${common[@]}" "$@" \
    >"$out/$name.log" 2>&1 || echo "bench/fleet.sh: $name ended with $? (see $out/$name.log)"
}

for clock in lockstep realtime; do
  for n in "${size_list[@]}"; do
    run "$clock-n$n" --set clock="$clock" --set vehicles="$n"
  done
done

# Two hosts on this machine (deploy/netns.sh).
hosts_ok=0
if (( split || netem )); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "bench/fleet.sh: the split runs need root (network namespaces): skipped"
  else
    command -v ip >/dev/null || { apt-get update -qq && apt-get install -y -qq iproute2 >/dev/null; }
    # shellcheck source=deploy/netns.sh
    source "$repo/deploy/netns.sh"
    if uvms_netns_up uvms-bsim 10.231.250.1 uvms-bctl 10.231.250.2; then
      hosts_ok=1
      trap 'uvms_netns_down uvms-bsim uvms-bctl' EXIT
    fi
  fi
fi
split_sets=(--set 'hosts=[{name: sim, address: 10.231.250.1}, {name: ctl, address: 10.231.250.2}]'
            --set processes.0.host=sim --set processes.1.host=sim --set processes.2.host=ctl
            --set processes.3.host=ctl --set processes.4.host=ctl)
run_split() { # run_split NAME [compose up args...]
  local name=$1; shift
  echo "bench/fleet.sh: $name (two hosts)"
  ip netns exec uvms-bctl "$compose" up "$scenario" --host ctl --out "$out/$name/ctl" --quiet \
    --timeout 900 "${common[@]}" "${split_sets[@]}" "$@" >"$out/$name.ctl.log" 2>&1 &
  local ctl=$!
  ip netns exec uvms-bsim "$compose" up "$scenario" --host sim --out "$out/$name/sim" --quiet \
    --timeout 900 "${common[@]}" "${split_sets[@]}" "$@" >"$out/$name.sim.log" 2>&1 ||
    echo "bench/fleet.sh: $name ended with $? (see $out/$name.sim.log)"
  wait "$ctl" || true
}
largest=${size_list[-1]}
if (( split && hosts_ok )); then
  for clock in lockstep realtime; do
    run_split "$clock-n$largest-split" --set clock="$clock" --set vehicles="$largest"
  done
fi
netem_ok=0
if (( netem && hosts_ok )); then
  if ip netns exec uvms-bsim tc qdisc add dev uvms-bsim0 root netem delay 1ms 2>"$out/netem.err"; then
    ip netns exec uvms-bsim tc qdisc del dev uvms-bsim0 root
    netem_ok=1
    for d in 0 1 5; do
      for n in uvms-bsim uvms-bctl; do
        ip netns exec "$n" tc qdisc del dev "${n}0" root 2>/dev/null || true
        (( d > 0 )) && ip netns exec "$n" tc qdisc add dev "${n}0" root netem delay "${d}ms"
      done
      run_split "realtime-netem-${d}ms" --set clock=realtime --set vehicles=1
    done
  else
    echo "bench/fleet.sh: no netem on this kernel ($(head -c 200 "$out/netem.err" | tr '\n' ' ')): the delay table is skipped"
  fi
fi

"$PY" - "$out" "$duration" "$instances" "$netem_ok" "${size_list[@]}" <<'EOF'
import json, os, re, sys
out, duration, instances, netem_ok = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
sizes = [int(x) for x in sys.argv[5:]]

def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None

def figures(s, n):
    if s is None:
        return None
    fleet = s.get("fleet", {})
    solves = 0
    for name, node in s.get("nodes", {}).items():
        solves += node.get("optimizer", {}).get("solves", 0) if isinstance(node, dict) else 0
    wall = s.get("wall_s") or 0
    shares = [v.get("late_commands_share") for v in s.get("vehicles", [s])]
    shares = [x for x in shares if x is not None]
    return {
        "vehicles": n,
        "outcome": s.get("outcome"),
        "rtf": s.get("real_time_factor"),
        "wall_s": wall,
        "solves_per_vehicle_per_s": solves / n / wall if wall else None,
        "deadline_misses": fleet.get("deadline_misses", s.get("deadline_misses")),
        "degraded_steps": fleet.get("degraded_steps", s.get("degraded_steps")),
        "late_commands_share": sum(shares) / len(shares) if shares else None,
        "ee_rms_m_max": fleet.get("ee_error_rms_m_max", s.get("ee_error_rms_m")),
        "loop_latency_us": s.get("loop_latency_us"),
        "recording_ok": s.get("recording_check", {}).get("ok"),
        "deterministic": s.get("deterministic"),
    }

cyc = {}
try:
    text = open(os.path.join(out, "cyclictest.txt")).read()
    hist = [(int(a), int(b)) for a, b in re.findall(r"^(\d+)\s+(\d+)", text, re.M)]
    total = sum(c for _, c in hist)
    if total:
        acc, p50, p99 = 0, None, None
        for us, c in hist:
            acc += c
            if p50 is None and acc >= 0.5 * total: p50 = us
            if p99 is None and acc >= 0.99 * total: p99 = us
        over = re.search(r"# Histogram Overflows: (\d+)", text)
        cyc = {"p50_us": p50, "p99_us": p99,
               "over_1ms_share": (int(over.group(1)) / total) if over else 0.0}
except OSError:
    pass

res = {"duration_s": duration, "instances": instances, "cyclictest": cyc, "runs": {}}
def fmt(v, d=2):
    if v is None: return "-"
    if isinstance(v, float): return f"{v:.{d}f}"
    return str(v)
print()
print(f"cyclictest (SCHED_FIFO 50, 1 kHz, 10 s): p50 {cyc.get('p50_us', '-')} us, p99 {cyc.get('p99_us', '-')} us, over 1 ms {fmt(cyc.get('over_1ms_share'), 4)}")
for clock in ("lockstep", "realtime"):
    print()
    print(f"{clock}, pool of {instances}, {duration:g} s simulated:")
    print("| vehicles | hosts | outcome | RTF | solves / vehicle / s | deadline misses | late commands | degraded steps | ee RMS max (m) | recording |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = [(n, f"{clock}-n{n}/summary.json", "1") for n in sizes]
    rows.append((sizes[-1], f"{clock}-n{sizes[-1]}-split/sim/summary.json", "2"))
    for n, rel, hosts in rows:
        f = figures(load(os.path.join(out, rel)), n)
        if f is None:
            continue
        res["runs"][rel] = f
        print(f"| {n} | {hosts} | {f['outcome']} | {fmt(f['rtf'])} | {fmt(f['solves_per_vehicle_per_s'])} | {f['deadline_misses']} | {fmt(f['late_commands_share'], 4)} | {f['degraded_steps']} | {fmt(f['ee_rms_m_max'], 6)} | {'ok' if f['recording_ok'] else 'not ok'} |")
if netem_ok:
    print()
    print("realtime, one vehicle split across two hosts, delay on the veth pair (tc netem):")
    print("| delay | loop latency p50 / p99 (us) | late commands | ee RMS (m) |")
    print("|---|---|---|---|")
    for d in (0, 1, 5):
        s = load(os.path.join(out, f"realtime-netem-{d}ms/sim/summary.json"))
        if s is None: continue
        lat = s.get("loop_latency_us", {})
        late = s.get("late_commands_share")
        res["runs"][f"netem-{d}ms"] = {"loop_latency_us": lat, "late_commands_share": late, "ee_rms_m": s.get("ee_error_rms_m")}
        print(f"| {d} ms | {fmt(lat.get('p50'),0)} / {fmt(lat.get('p99'),0)} | {fmt(late, 4)} | {fmt(s.get('ee_error_rms_m'), 6)} |")
with open(os.path.join(out, "fleet.json"), "w") as f:
    json.dump(res, f, indent=2)
print()
print(f"bench/fleet.sh: {os.path.join(out, 'fleet.json')}")
EOF
