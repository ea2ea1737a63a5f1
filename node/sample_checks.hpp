#pragma once
// What a node accepts from DDS (DESIGN.md section 10.5): the content rules of every topic,
// pure functions of a sample and the run's limits. node/intake.hpp applies them, with the
// writer binding, at every reader; the fuzz target applies them to arbitrary bytes.
//
// A sample is refused when a floating-point member is not finite, when a value is outside what
// the run can produce (a seq past the run's last state, a torque 100 times the eq. 39 limits), or
// when its header is inconsistent (state_seq after seq). Other vehicles' samples are not refused
// here: the nodes pass them over (topics are keyed by vehicle).

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>
#include <type_traits>

#include "config/scenario.hpp"
#include "dds/fields.hpp"
#include "dds/topics.hpp"

namespace uvms::node {

/// Why a sample was refused (counted per topic and reason: metrics "rejected").
enum class Reject : std::uint8_t {
  kNonFinite,      ///< a NaN or Inf member
  kOutOfRange,     ///< a value no run of this scenario produces
  kSequence,       ///< seq or state_seq past the run's last state, or state_seq after seq
  kForeignWriter,  ///< not the writer this node is bound to (node/intake.hpp)
  kCount
};
constexpr std::size_t kRejectReasons = static_cast<std::size_t>(Reject::kCount);
/// "non_finite", "out_of_range", "sequence", "foreign_writer".
std::string_view reject_name(Reject r);

/// The bounds the checks use, from the scenario.
struct SampleLimits {
  std::uint64_t last_seq = 0;        ///< the run's last state (lockstep::run_steps)
  std::array<double, 12> tau_max{};  ///< eq. 39 limits (plant.tau_max)
  double torque_factor = 100.0;      ///< every torque: |tau_i| <= this x tau_max_i
  double kinematic_max = 1e6;        ///< |q|, |dq|, |ddq|, |nu|, pose, reference: m, rad, s
};
SampleLimits sample_limits(const config::Scenario& s);

namespace detail {
// Every floating-point member (arrays included) finite.
template <class T>
bool all_finite(const T& m) {
  bool ok = true;
  msg::visit_fields(m, [&](std::string_view, const auto& value) {
    using V = std::remove_cvref_t<decltype(value)>;
    if constexpr (dds::detail::IsStdArray<V>::value) {
      if constexpr (std::is_floating_point_v<typename V::value_type>) {
        for (double x : value) ok = ok && std::isfinite(x);
      }
    } else if constexpr (std::is_floating_point_v<V>) {
      ok = ok && std::isfinite(value);
    }
  });
  return ok;
}
template <std::size_t N>
bool within(const std::array<double, N>& v, double bound) {
  for (double x : v) {
    if (std::abs(x) > bound) return false;
  }
  return true;
}
inline bool within(const std::array<double, 12>& v, const std::array<double, 12>& tau_max,
                   double factor) {
  for (std::size_t i = 0; i < 12; ++i) {
    if (std::abs(v[i]) > factor * tau_max[i]) return false;
  }
  return true;
}
inline std::optional<Reject> header(std::uint64_t seq, std::uint64_t state_seq, std::int64_t t_ns,
                                    const SampleLimits& l) {
  if (seq > l.last_seq || state_seq > seq) return Reject::kSequence;
  if (t_ns < 0) return Reject::kOutOfRange;
  return std::nullopt;
}
}  // namespace detail

/// nullopt: accepted.
inline std::optional<Reject> check(const uvms::State& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  if (auto r = detail::header(m.seq(), m.state_seq(), m.t_ns(), l)) return r;
  const double k = l.kinematic_max;
  if (!detail::within(m.q(), k) || !detail::within(m.dq(), k) || !detail::within(m.ddq(), k) ||
      !detail::within(m.nu(), k) || !detail::within(m.ee_pose(), k) ||
      !detail::within(m.quat(), 1.5) ||
      !detail::within(m.tau_applied(), l.tau_max, l.torque_factor) ||
      !detail::within(m.tau_commanded(), l.tau_max, l.torque_factor)) {
    return Reject::kOutOfRange;
  }
  return std::nullopt;
}
inline std::optional<Reject> check(const uvms::Command& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  if (auto r = detail::header(m.seq(), m.state_seq(), m.t_ns(), l)) return r;
  // The controller saturates its output to eq. 39, but a command past the limits is the
  // plant's to clip and count (tau_limit_violations): refused only far beyond them.
  if (!detail::within(m.tau(), l.tau_max, l.torque_factor)) return Reject::kOutOfRange;
  return std::nullopt;
}
inline std::optional<Reject> check(const uvms::Estimate& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  if (auto r = detail::header(m.seq(), m.state_seq(), m.t_ns(), l)) return r;
  if (!detail::within(m.tau_c(), l.tau_max, l.torque_factor)) return Reject::kOutOfRange;
  return std::nullopt;
}
inline std::optional<Reject> check(const uvms::Reference& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  if (auto r = detail::header(m.seq(), m.state_seq(), m.t_ns(), l)) return r;
  const double k = l.kinematic_max;
  if (!detail::within(m.q_d(), k) || !detail::within(m.dq_d(), k) ||
      !detail::within(m.ddq_d(), k) || !detail::within(m.ee_d(), k)) {
    return Reject::kOutOfRange;
  }
  return std::nullopt;
}
/// The gain set's own checks (SPD X, positive gains) stay with the consumer
/// (control::Controller::offer_gains); this is the transport-level part.
inline std::optional<Reject> check(const uvms::Gains& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  if (m.state_seq() > l.last_seq || m.t_ns() < 0) return Reject::kSequence;
  const double k = l.kinematic_max;
  if (!detail::within(m.p(), k) || !detail::within(m.v(), k) || !detail::within(m.x11(), k) ||
      !detail::within(m.x12(), k) || !detail::within(m.x22(), k) || !detail::within(m.w1(), k) ||
      !detail::within(m.w2(), k) || !detail::within(m.lambda(), k) || std::abs(m.gamma()) > k) {
    return Reject::kOutOfRange;
  }
  return std::nullopt;
}
inline std::optional<Reject> check(const uvms::Truth& m, const SampleLimits& l) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  return detail::header(m.seq(), m.state_seq(), m.t_ns(), l);
}
inline std::optional<Reject> check(const uvms::Health& m, const SampleLimits&) {
  if (!detail::all_finite(m)) return Reject::kNonFinite;
  return std::nullopt;
}

}  // namespace uvms::node
