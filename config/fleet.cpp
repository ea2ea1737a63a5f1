// Fleets (DESIGN.md section 10.6): which vehicles a run has, what each one's seed, start and
// object are, and which optimiser instances solve for it.
#include <algorithm>
#include <charconv>

#include "config/scenario.hpp"

namespace uvms::config {
namespace {

// The value of `--set KEY=V` (or a bare `KEY=V`) in a process's arguments.
template <class T>
std::optional<T> set_value(const ProcessConfig& p, std::string_view key) {
  std::optional<T> out;
  for (const auto& a : p.args) {
    if (a.size() <= key.size() + 1 || a.compare(0, key.size(), key) != 0 || a[key.size()] != '=') {
      continue;
    }
    T v{};
    const char* b = a.data() + key.size() + 1;
    const char* e = a.data() + a.size();
    if (auto [ptr, ec] = std::from_chars(b, e, v); ec == std::errc() && ptr == e) out = v;
  }
  return out;
}

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

std::vector<std::uint32_t> fleet_vehicles(const Scenario& s) {
  if (s.vehicles <= 1) return {s.vehicle};
  std::vector<std::uint32_t> v(s.vehicles);
  for (std::uint32_t k = 0; k < s.vehicles; ++k) v[k] = k;
  return v;
}

std::uint64_t vehicle_seed(const Scenario& s) {
  return s.vehicle == 0 ? s.seed : splitmix(s.seed ^ splitmix(s.vehicle));
}

InitialSection initial_of(const Scenario& s) {
  InitialSection i = s.initial;
  for (int a = 0; a < 3; ++a) i.position[a] += s.vehicle * s.fleet_offset_m[a];
  return i;
}

TargetSection target_of(const Scenario& s) {
  TargetSection t = s.target;
  for (int a = 0; a < 3; ++a) t.object_position[a] += s.vehicle * s.fleet_offset_m[a];
  return t;
}

bool serves(const Scenario& s, int instance, std::uint32_t vehicle) {
  const auto fleet = fleet_vehicles(s);
  const auto it = std::find(fleet.begin(), fleet.end(), vehicle);
  const int k = std::max(1, s.optimizer.instances);
  if (it == fleet.end() || instance < 0 || instance >= k) return false;
  const int n = static_cast<int>(fleet.size());
  const int index = static_cast<int>(it - fleet.begin());
  return k >= n ? instance % n == index : index % k == instance;
}

int islands_of(const Scenario& s, std::uint32_t vehicle) {
  int n = 0;
  for (int j = 0; j < s.optimizer.instances; ++j) n += serves(s, j, vehicle) ? 1 : 0;
  return n;
}

std::optional<std::uint32_t> process_vehicle(const ProcessConfig& p) {
  return set_value<std::uint32_t>(p, "vehicle");
}

std::optional<int> process_instance(const ProcessConfig& p) {
  return set_value<int>(p, "optimizer.instance");
}

}  // namespace uvms::config
