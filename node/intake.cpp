#include "node/intake.hpp"

#include <algorithm>

#include "lockstep/protocol.hpp"

namespace uvms::node {

std::string_view reject_name(Reject r) {
  switch (r) {
    case Reject::kNonFinite:
      return "non_finite";
    case Reject::kOutOfRange:
      return "out_of_range";
    case Reject::kSequence:
      return "sequence";
    case Reject::kForeignWriter:
      return "foreign_writer";
    case Reject::kCount:
      break;
  }
  return "unknown";
}

SampleLimits sample_limits(const config::Scenario& s) {
  SampleLimits l;
  l.last_seq = lockstep::run_steps(s);
  l.tau_max = s.plant.tau_max;
  return l;
}

WriterRule writer_rule(std::string_view topic) {
  if (topic == "uvms/state" || topic == "uvms/truth") return {{"plant"}, true};
  if (topic == "uvms/estimate") return {{"observer"}, true};
  if (topic == "uvms/command" || topic == "uvms/reference") return {{"controller"}, true};
  if (topic == "uvms/gains") return {{"optimizer"}, false};
  return {{}, false};  // uvms/health: every node of the run
}

Intake::Intake(dds::Participant& p, Identity self, SampleLimits limits)
    : p_(p), self_(std::move(self)), limits_(limits) {}

Intake::TopicGate& Intake::add(std::string_view topic, WriterRule rule) {
  TopicGate& g = gates_.emplace_back();
  g.topic = std::string(topic);
  g.rule = std::move(rule);
  g.seen.reserve(16);
  g.bound.reserve(32);
  return g;
}

std::optional<bool> Intake::entitled(const TopicGate& g, const dds::Guid& writer) const {
  const auto data = p_.peer_user_data(writer);
  if (!data) return std::nullopt;
  const auto id = parse_user_data(*data);
  if (!id) return false;
  if (!self_.run.empty() && id->run != self_.run) return false;
  return g.rule.roles.empty() ||
         std::find(g.rule.roles.begin(), g.rule.roles.end(), id->role) != g.rule.roles.end();
}

bool Intake::accept_writer(TopicGate& g, const dds::Guid& writer, std::uint32_t vehicle) {
  std::lock_guard lk(g.m);
  auto b = std::find_if(g.bound.begin(), g.bound.end(),
                        [&](const auto& e) { return e.first == vehicle; });
  if (b != g.bound.end() && writer == b->second) return true;
  auto it =
      std::find_if(g.seen.begin(), g.seen.end(), [&](const auto& e) { return e.first == writer; });
  bool ok = false;
  if (it != g.seen.end()) {
    ok = it->second;
  } else {
    const auto e = entitled(g, writer);
    if (!e) return false;  // not discovered yet: asked again with its next sample
    ok = *e;
    if (g.seen.size() == g.seen.capacity()) g.seen.erase(g.seen.begin());  // oldest first
    g.seen.emplace_back(writer, ok);
  }
  if (!ok) return false;
  if (!g.rule.single) return true;
  // A writer of the role: it takes the binding if there is none, or if the bound writer's
  // participant has left discovery (a restarted node); otherwise it is a duplicate.
  if (b != g.bound.end()) {
    if (p_.peer_user_data(b->second)) return false;
    b->second = writer;
    return true;
  }
  if (g.bound.size() == g.bound.capacity()) return false;  // more vehicles than a fleet has
  g.bound.emplace_back(vehicle, writer);
  return true;
}

std::uint64_t Intake::rejected() const {
  std::uint64_t n = 0;
  for (const auto& g : gates_) {
    for (const auto& c : g.counts) n += c.load(std::memory_order_relaxed);
  }
  return n;
}

nlohmann::json Intake::metrics() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& g : gates_) {
    for (std::size_t r = 0; r < kRejectReasons; ++r) {
      const auto n = g.counts[r].load(std::memory_order_relaxed);
      if (n == 0) continue;
      auto& t = j[g.topic];
      const std::string reason(reject_name(static_cast<Reject>(r)));
      t[reason] = (t.contains(reason) ? t[reason].get<std::uint64_t>() : 0) + n;
    }
  }
  return j;
}

}  // namespace uvms::node
