#pragma once
// Scenario sections `initial:`, `disturbance:` and `plant:` (DESIGN.md sections 3, 4, 8).

#include <array>
#include <string>
#include <vector>

#include "config/schema.hpp"

namespace uvms::config {

/// `initial:` the UVMS state at t = 0.
struct InitialSection {
  std::array<double, 3> position{0, 0, 0};        ///< NED (m)
  std::array<double, 3> rpy_deg{0, 0, 0};         ///< roll, pitch, yaw (deg)
  std::array<double, 6> q_m_deg{0, -45, -45, 0, 0, 0};
  std::array<double, 6> nu{0, 0, 0, 0, 0, 0};     ///< body velocity (m/s, rad/s)
  std::array<double, 6> dq_m_deg_s{0, 0, 0, 0, 0, 0};
  bool operator==(const InitialSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, InitialSection& s) {
  a.Field("position", s.position, {.unit = "m", .help = "vehicle position, NED"});
  a.Field("rpy_deg", s.rpy_deg, {.unit = "deg", .min = -180, .max = 180, .help = "roll, pitch, yaw"});
  a.Field("q_m_deg", s.q_m_deg, {.unit = "deg", .min = -360, .max = 360, .help = "joint angles"});
  a.Field("nu", s.nu, {.unit = "m/s, rad/s", .help = "body velocity"});
  a.Field("dq_m_deg_s", s.dq_m_deg_s, {.unit = "deg/s", .help = "joint rates"});
}

/// One step of the external disturbance: from t_s on, the wrench/torques are `value`.
struct DisturbanceStep {
  double t_s = 0;
  std::array<double, 12> value{};
  bool operator==(const DisturbanceStep&) const = default;
};

template <class Archive>
void Visit(Archive& a, DisturbanceStep& s) {
  a.Field("t_s", s.t_s, {.unit = "s", .min = 0, .help = "time the value starts", .required = true});
  a.Field("value", s.value,
          {.unit = "N, N m", .help = "body wrench (3 forces, 3 moments) + 6 joint torques",
           .required = true});
}

/// `disturbance:` external disturbance in the frame of tau (body wrench + joint torques),
/// the sum of a piecewise-constant profile, a sinusoid, seeded noise, and an ocean current.
struct DisturbanceSection {
  bool enabled = true;
  /// Per channel: the value of the latest step with t_s <= t, summed over channels given
  /// as separate lists. The default is DESIGN.md section 8.
  std::vector<DisturbanceStep> steps{
      {5.0, {200, 200, 200, 50, 50, 50, 0, 0, 0, 0, 0, 0}},
      {10.0, {200, 200, 200, 50, 50, 50, 10, 10, 10, 10, 10, 10}},
      {15.0, {-200, 150, -100, -50, 30, 40, 10, 10, 10, 10, 10, 10}}};
  std::array<double, 12> sine_amplitude{};
  double sine_frequency_hz = 0.1;
  std::array<double, 12> noise_std{};
  std::array<double, 3> current{0, 0, 0};  ///< inertial (NED) water velocity (m/s)
  bool operator==(const DisturbanceSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, DisturbanceSection& s) {
  a.Field("enabled", s.enabled, {.help = "false: no external disturbance, no current"});
  a.Field("steps", s.steps, {.help = "piecewise-constant profile (paper Fig. 6; values are ours)"});
  a.Field("sine_amplitude", s.sine_amplitude, {.unit = "N, N m", .help = "sinusoid amplitude per channel"});
  a.Field("sine_frequency_hz", s.sine_frequency_hz, {.unit = "Hz", .min = 0, .max = 100, .help = "sinusoid frequency"});
  a.Field("noise_std", s.noise_std, {.unit = "N, N m", .min = 0, .help = "seeded white noise per step"});
  a.Field("current", s.current, {.unit = "m/s", .help = "ocean current, NED (hydrodynamics see relative velocity)"});
}

/// `plant:` integration, actuator limits and the realtime safety fallback.
struct PlantSection {
  double dt_s = 0.001;
  std::array<double, 12> tau_max{2000, 2000, 2000, 2000, 2000, 2000, 500, 500, 500, 500, 500, 500};
  int command_timeout_periods = 5;
  double safe_joint_damping = 50.0;
  int extra_state_readers = 0;
  bool operator==(const PlantSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, PlantSection& s) {
  a.Field("dt_s", s.dt_s, {.unit = "s", .min = 1e-5, .max = 0.1, .help = "RK4 step (= state period)"});
  a.Field("tau_max", s.tau_max,
          {.unit = "N, N m", .min = 0, .min_exclusive = true,
           .help = "actuator limits, paper eq. 39: |tau_i| <= tau_max_i"});
  a.Field("command_timeout_periods", s.command_timeout_periods,
          {.min = 1, .max = 10000,
           .help = "realtime: a command older than this many periods is replaced by the safe command"});
  a.Field("safe_joint_damping", s.safe_joint_damping,
          {.unit = "N m s/rad", .min = 0, .help = "safe command: zero thrust, tau_m = -k dq_m"});
  a.Field("extra_state_readers", s.extra_state_readers,
          {.min = 0, .max = 64,
           .help = "uvms/state readers outside the process list (a tool's, a test's) that the "
                   "plant also waits for, up to dds.discovery_timeout_s, before state 0; the "
                   "graph's own (recorder, observer, controller, optimiser instances) are "
                   "counted from processes"});
}

}  // namespace uvms::config
