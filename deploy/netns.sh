# Test hosts on one machine (DESIGN.md section 10.6), sourced by deploy/multihost-demo, the
# multi-host test and bench/fleet.sh: network namespaces joined by a veth pair, each with a
# private address. Needs root and iproute2.

# uvms_netns_up NS_A ADDR_A NS_B ADDR_B: makes both namespaces (lo up), a veth pair NS_A0 (in
# NS_A, ADDR_A/24) and NS_B0 (in NS_B, ADDR_B/24). Any earlier namespaces of those names go
# first. Prints one line and returns 2 if the kernel or the user cannot.
uvms_netns_up() {
  local a=$1 aa=$2 b=$3 ba=$4
  uvms_netns_down "$a" "$b"
  if ! ip netns add "$a" 2>/dev/null; then
    echo "netns: cannot make network namespace '$a' (needs root and a kernel with network namespaces)" >&2
    return 2
  fi
  ip netns add "$b"
  ip link add "${a}0" type veth peer name "${b}0"
  ip link set "${a}0" netns "$a"
  ip link set "${b}0" netns "$b"
  ip -n "$a" addr add "$aa/24" dev "${a}0"
  ip -n "$b" addr add "$ba/24" dev "${b}0"
  for n in "$a" "$b"; do
    ip -n "$n" link set lo up
    ip -n "$n" link set "${n}0" up
  done
}

# uvms_netns_down NS...: removes the namespaces (and with them the veth pair).
uvms_netns_down() {
  local n
  for n in "$@"; do
    ip netns pids "$n" 2>/dev/null | xargs -r kill -KILL 2>/dev/null || true
    ip netns del "$n" 2>/dev/null || true
  done
}
