// The scenario's network (DESIGN.md section 10.6): dds.interfaces, dds.peers, dds.discovery,
// hosts: and each process's host.
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <algorithm>
#include <map>
#include <set>

#include "config/scenario.hpp"
#include "config/yaml_reader.hpp"

namespace uvms::config {
namespace {

bool is_ipv4(const std::string& a) {
  in_addr out{};
  return inet_pton(AF_INET, a.c_str(), &out) == 1;
}

// name -> IPv4 address of this host's interfaces (the first address of each).
std::map<std::string, std::string> interfaces() {
  std::map<std::string, std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN] = {};
    const auto* sin = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (inet_ntop(AF_INET, &sin->sin_addr, buf, sizeof buf) != nullptr) {
      out.emplace(i->ifa_name, buf);
    }
  }
  freeifaddrs(list);
  return out;
}

// "ADDRESS[:PORT]" -> (address, port); port 0 when malformed.
std::pair<std::string, int> split_server(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return {text, 11811};
  const std::string port = text.substr(colon + 1);
  int p = 0;
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return {text.substr(0, colon), 0};
  }
  p = std::stoi(port);
  return {text.substr(0, colon), p >= 1 && p <= 65535 ? p : 0};
}

bool valid_name(const std::string& n) {
  return !n.empty() && n.size() <= kMaxProcessNameLength &&
         std::all_of(n.begin(), n.end(), [](char ch) {
           return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
         });
}

}  // namespace

std::optional<std::string> interface_address(const std::string& name) {
  if (is_ipv4(name)) return name;
  const auto all = interfaces();
  const auto it = all.find(name);
  if (it == all.end()) return std::nullopt;
  return it->second;
}

std::string interface_list() {
  std::string out;
  for (const auto& [name, address] : interfaces()) {
    out += (out.empty() ? "" : ", ") + name + " " + address;
  }
  return out.empty() ? "none" : out;
}

void Validate(SectionChecker& c, const DdsConfig& s) {
  if (s.interfaces.empty()) c.fail({"interfaces"}, "needs at least one address or interface name");
  for (std::size_t i = 0; i < s.peers.size(); ++i) {
    if (!is_ipv4(s.peers[i])) {
      c.fail({"peers", i}, detail::cat("'", s.peers[i], "' is not an IPv4 address"));
    }
  }
  if (!s.discovery_server.empty()) {
    const auto [address, port] = split_server(s.discovery_server);
    if (!is_ipv4(address) || port == 0) {
      c.fail({"discovery_server"}, detail::cat("'", s.discovery_server,
                                               "' is not ADDRESS[:PORT] (IPv4, port 1-65535)"));
    }
  }
}

// The host cross-checks of Validate(Scenario) (scenario.cpp).
void validate_hosts(SectionChecker& c, const Scenario& s) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.hosts.size(); ++i) {
    const auto& h = s.hosts[i];
    if (!valid_name(h.name)) {
      c.fail({"hosts", i, "name"},
             detail::cat("'", h.name, "' is not a valid host name (use 1-",
                         std::to_string(kMaxProcessNameLength), " of a-z, 0-9, _ and -)"));
    }
    if (!names.insert(h.name).second) {
      c.fail({"hosts", i, "name"}, "duplicate host name '" + h.name + "'");
    }
    if (!is_ipv4(h.address)) {
      c.fail({"hosts", i, "address"}, detail::cat("'", h.address, "' is not an IPv4 address"));
    }
    const bool used = std::any_of(s.processes.begin(), s.processes.end(),
                                  [&](const ProcessConfig& p) { return p.host == h.name; });
    if (!used) {
      c.fail({"hosts", i, "name"},
             detail::cat("host '", h.name, "' runs no process (name it in a process's host:)"));
    }
  }
  // Interface names are this host's; with hosts: each process uses its host's address.
  for (std::size_t i = 0; s.hosts.empty() && i < s.dds.interfaces.size(); ++i) {
    if (!interface_address(s.dds.interfaces[i])) {
      c.fail({"dds", "interfaces", i}, detail::cat("unknown interface '", s.dds.interfaces[i],
                                                   "' (this host has: ", interface_list(), ")"));
    }
  }
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  for (std::size_t i = 0; i < s.processes.size(); ++i) {
    const auto& p = s.processes[i];
    if (s.hosts.empty() && !p.host.empty()) {
      c.fail({"processes", i, "host"},
             detail::cat("'", p.host, "' but the scenario has no hosts: (add hosts: with its "
                                      "name and address)"));
    }
    if (!s.hosts.empty() && p.host.empty()) {
      c.fail({"processes", i, "host"},
             detail::cat("process '", p.name, "' runs on no host: with hosts:, every process "
                                              "names one (", known, ")"));
    }
    if (!s.hosts.empty() && !names.count(p.host)) {
      c.fail({"processes", i, "host"},
             detail::cat("unknown host '", p.host, "' (hosts: ", known, ")"));
    }
  }
  if (s.dds.discovery == DiscoveryMode::kServer) {
    const bool cyclone_graph = s.dds.vendor == DdsVendor::kCyclonedds;
    for (std::size_t i = 0; i < s.processes.size(); ++i) {
      const auto v = s.processes[i].vendor;
      if (v == ProcessVendor::kCyclonedds || (v == ProcessVendor::kDefault && cyclone_graph)) {
        c.fail({"dds", "discovery"},
               detail::cat("server needs Fast DDS for every process (Cyclone cannot be a client "
                           "of the Fast DDS discovery server), but process '",
                           s.processes[i].name, "' runs on cyclonedds: set dds.vendor: fastdds"));
      }
    }
    if (s.processes.empty() && cyclone_graph) {
      c.fail({"dds", "discovery"}, "server needs dds.vendor: fastdds");
    }
  }
}

std::string discovery_host(const Scenario& s) {
  if (s.hosts.empty()) return "";
  for (const auto& p : s.processes) {
    if (is_recorder(p) && !p.host.empty()) return p.host;
  }
  return s.hosts.front().name;
}

int participants_in_graph(const Scenario& s) {
  int n = 0;
  for (const auto& p : s.processes) {
    const bool explicit_instance = process_instance(p).has_value();
    const auto exe = std::filesystem::path(p.command).filename();
    if (exe == "fastdds") continue;  // the discovery server: counted below
    n += exe == "uvms-optimizer" && !explicit_instance ? std::max(0, s.optimizer.instances) : 1;
  }
  n += std::max<int>(1, static_cast<int>(s.hosts.size())) + 8;
  if (s.dds.discovery == DiscoveryMode::kServer) ++n;
  return std::max(32, n);
}

NetworkPlan network_plan(const Scenario& s) {
  NetworkPlan plan;
  for (const auto& i : s.dds.interfaces) {
    const auto a = interface_address(i);
    if (!a) throw ConfigError("dds.interfaces: unknown interface '" + i + "' (this host has: " +
                              interface_list() + ")");
    if (std::find(plan.interfaces.begin(), plan.interfaces.end(), *a) == plan.interfaces.end()) {
      plan.interfaces.push_back(*a);
    }
  }
  plan.peers = s.dds.peers.empty() ? plan.interfaces : s.dds.peers;
  plan.server = s.dds.discovery == DiscoveryMode::kServer;
  if (plan.server) {
    const auto [address, port] =
        split_server(s.dds.discovery_server.empty() ? plan.interfaces.front()
                                                    : s.dds.discovery_server);
    plan.server_address = address;
    plan.server_port = port;
  }
  plan.participants = participants_in_graph(s);
  return plan;
}

Scenario scenario_for_host(Scenario s, const std::string& host) {
  const auto it = std::find_if(s.hosts.begin(), s.hosts.end(),
                               [&](const HostConfig& h) { return h.name == host; });
  if (it == s.hosts.end()) {
    std::string known;
    for (const auto& h : s.hosts) known += (known.empty() ? "" : ", ") + h.name;
    throw ConfigError("--host " + host + ": no such host in hosts: (" +
                      (known.empty() ? "the scenario has none" : known) + ")");
  }
  s.dds.interfaces = {it->address};
  std::vector<std::string> peers = s.dds.peers;
  for (const auto& h : s.hosts) {
    if (std::find(peers.begin(), peers.end(), h.address) == peers.end()) {
      peers.push_back(h.address);
    }
  }
  s.dds.peers = peers;
  if (s.dds.discovery == DiscoveryMode::kServer && s.dds.discovery_server.empty()) {
    const std::string server_host = discovery_host(s);
    for (const auto& h : s.hosts) {
      if (h.name == server_host) s.dds.discovery_server = h.address + ":11811";
    }
  }
  return s;
}

}  // namespace uvms::config
