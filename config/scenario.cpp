#include "config/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <system_error>

#include "config/yaml_reader.hpp"

#ifndef UVMS_INSTALLED_DATA_DIR
#define UVMS_INSTALLED_DATA_DIR "/usr/local/share/uvms"
#endif

namespace uvms::config {

void validate_hosts(SectionChecker& c, const Scenario& s);  // network.cpp

void Validate(SectionChecker& c, const ProcessConfig& s) {
  const bool valid_chars = std::all_of(s.name.begin(), s.name.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
  });
  if (s.name.empty() || s.name.size() > kMaxProcessNameLength || !valid_chars) {
    c.fail({"name"}, detail::cat("'", s.name, "' is not a valid process name (use 1-",
                                 std::to_string(kMaxProcessNameLength),
                                 " characters from a-z, 0-9, _ and -)"));
  }
  const ResolvedSched r = resolve_sched(s);
  const bool realtime = r.policy == SchedPolicy::kFifo || r.policy == SchedPolicy::kRr;
  if (s.priority > 0 && !realtime) {
    c.fail({"priority"}, detail::cat("applies to sched fifo and rr only; this process runs on '",
                                     std::string(enum_name(r.policy)), "'"));
  }
  if (s.nice != 0 && r.policy != SchedPolicy::kOther && r.policy != SchedPolicy::kBatch) {
    c.fail({"nice"}, detail::cat("applies to sched other and batch only; this process runs on '",
                                 std::string(enum_name(r.policy)), "'"));
  }
}

ResolvedSched resolve_sched(const ProcessConfig& p) {
  ResolvedSched r;
  r.policy = p.sched;
  r.nice = p.nice;
  if (r.policy == SchedPolicy::kAuto) {
    const std::string exe = std::filesystem::path(p.command).filename().string();
    if (exe == "uvms-plant" || exe == "uvms-controller" || exe == "uvms-observer") {
      r.policy = SchedPolicy::kFifo;
    } else if (exe == "uvms-optimizer") {
      // Realtime: the gains are asynchronous, a late solve only delays them (uvms-compose runs
      // it on other in lockstep, where the loop waits for them).
      r.policy = SchedPolicy::kIdle;
    } else {
      r.policy = SchedPolicy::kOther;  // the recorder: on idle it would starve (DESIGN.md 10.3)
    }
  }
  if (r.policy == SchedPolicy::kFifo || r.policy == SchedPolicy::kRr) {
    r.priority = p.priority > 0 ? p.priority : kDefaultRealtimePriority;
  }
  return r;
}

void Validate(SectionChecker& c, const Scenario& s) {
  // The Riccati design's W = K X is [0, -1/rho^2] (times 1 - 1e-3): inside the gains' W bound,
  // or the controller would reject every solution of the structured space.
  for (int group = 0; group < 2; ++group) {
    const double rho = resolved_weights(s.hinf, group).rho;
    if (1.0 / (rho * rho) > s.gains.w_max) {
      c.fail({"hinf", group == 0 ? "vehicle" : "arm", "rho"},
             detail::cat("rho = ", format_number(rho), " gives W = -1/rho^2 = ",
                         std::to_string(-1.0 / (rho * rho)), " outside gains.w_max = ",
                         format_number(s.gains.w_max), ": raise gains.w_max or rho"));
    }
  }
  // The controller answers every state of the plant (lockstep) and runs at its period
  // (realtime); the optimiser's sampled-loop check uses 1 / rate_hz.
  if (std::abs(s.controller.rate_hz * s.plant.dt_s - 1.0) > 1e-9) {
    c.fail({"controller", "rate_hz"},
           detail::cat(format_number(s.controller.rate_hz), " Hz does not match plant.dt_s = ",
                       format_number(s.plant.dt_s), " s (", format_number(1.0 / s.plant.dt_s),
                       " Hz): the controller answers every state; set rate_hz to 1 / dt_s"));
  }
  // The default gains lie within the bounds that the controller checks every gain set against
  // (and that the optimiser searches).
  const auto& g = s.gains;
  const struct {
    const char* key;
    const std::array<double, 12>* values;
    double lo, hi;
    const char* lo_key;
    const char* hi_key;
  } bounded[] = {{"p", &g.p, g.p_min, g.p_max, "p_min", "p_max"},
                 {"v", &g.v, g.v_min, g.v_max, "v_min", "v_max"},
                 {"lambda", &g.lambda, g.lambda_min, g.lambda_max, "lambda_min", "lambda_max"}};
  for (const auto& b : bounded) {
    if (!(b.lo < b.hi)) {
      c.fail({"gains", b.hi_key},
             detail::cat("gains.", b.lo_key, " = ", format_number(b.lo), " must be below gains.",
                         b.hi_key, " = ", format_number(b.hi)));
    }
    for (std::size_t i = 0; i < 12; ++i) {
      const double v = (*b.values)[i];
      if (v < b.lo || v > b.hi) {
        c.fail({"gains", b.key},
               detail::cat("gains.", b.key, "[", std::to_string(i), "] = ", format_number(v),
                           " is outside [gains.", b.lo_key, ", gains.", b.hi_key, "] = [",
                           format_number(b.lo), ", ", format_number(b.hi),
                           "]: the controller would reject its own defaults"));
      }
    }
  }
  // Lockstep with an optimiser: the gains of period n are solved on state n P and switch in
  // at n P + delay_steps, which must come after the solve's state.
  if (s.clock == Clock::kLockstep && s.optimizer.instances > 0 && g.delay_steps < 1) {
    c.fail({"gains", "delay_steps"},
           "must be >= 1 with optimizer.instances > 0 in lockstep (got 0): the gains solved on "
           "state n P can switch in at n P + 1 at the earliest");
  }
  if (s.optimizer.instance >= std::max(1, s.optimizer.instances)) {
    c.fail({"optimizer", "instance"},
           detail::cat("optimizer.instance = ", std::to_string(s.optimizer.instance),
                       " must be below max(1, optimizer.instances) = ",
                       std::to_string(std::max(1, s.optimizer.instances))));
  }
  // The realtime loops: the observer's and the controller's ticks and their waits for the
  // period's state fall within the period.
  const double period_us = s.plant.dt_s * 1e6;
  for (const auto& [key, phase] : {std::pair{"observer_phase_us", s.realtime.observer_phase_us},
                                   std::pair{"controller_phase_us", s.realtime.controller_phase_us}}) {
    if (phase + s.realtime.input_wait_us >= period_us) {
      c.fail({"realtime", key},
             detail::cat("realtime.", key, " + realtime.input_wait_us = ",
                         format_number(phase + s.realtime.input_wait_us),
                         " us must be below the period plant.dt_s = ", format_number(period_us),
                         " us: the answer must leave before the plant's next tick"));
    }
  }
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < s.processes.size(); ++i) {
    if (!seen.emplace(s.processes[i].name, i).second) {
      c.fail({"processes", i, "name"}, "duplicate process name '" + s.processes[i].name + "'");
    }
  }
  if (s.vehicles > 1 && s.vehicle >= s.vehicles) {
    c.fail({"vehicle"}, detail::cat("vehicle ", std::to_string(s.vehicle), " is not one of the fleet's 0..",
                                    std::to_string(s.vehicles - 1), " (vehicles: ",
                                    std::to_string(s.vehicles), ")"));
  }
  validate_hosts(c, s);
}

void Validate(SectionChecker& c, const HinfSection& s) {
  if (s.weights == HinfPreset::kCustom) {
    for (const auto& [key, group] : {std::pair{"vehicle", &s.vehicle}, std::pair{"arm", &s.arm}}) {
      if (group->c_e == 0 && group->c_de == 0) {
        c.fail({key}, "c_e and c_de are both 0: the H-infinity design has no output to weigh");
      }
    }
    return;
  }
  const HinfGroupWeights untouched{};
  for (const auto& [key, group] : {std::pair{"vehicle", &s.vehicle}, std::pair{"arm", &s.arm}}) {
    if (*group != untouched) {
      c.fail({key}, detail::cat("weights are given but hinf.weights is '", enum_name(s.weights),
                                "': set hinf.weights: custom to use them"));
    }
  }
}

HinfGroupWeights resolved_weights(const HinfSection& s, int group) {
  switch (s.weights) {
    case HinfPreset::kDefault: return HinfGroupWeights{};
    case HinfPreset::kUnit: return HinfGroupWeights{.c_e = 1.0, .c_de = 1.0, .rho = 1.0};
    case HinfPreset::kCustom: return group == 0 ? s.vehicle : s.arm;
  }
  return HinfGroupWeights{};
}

std::filesystem::path installed_data_dir() { return UVMS_INSTALLED_DATA_DIR; }

namespace {
bool runs(const ProcessConfig& process, std::string_view command) {
  return std::filesystem::path(process.command).filename() == command;
}
}  // namespace

bool is_recorder(const ProcessConfig& process) { return runs(process, "uvms-recorder"); }

std::size_t processes_in_graph(const Scenario& scenario, std::string_view command) {
  return static_cast<std::size_t>(
      std::count_if(scenario.processes.begin(), scenario.processes.end(),
                    [&](const ProcessConfig& p) { return runs(p, command); }));
}

std::size_t recorders_in_graph(const Scenario& scenario) {
  return processes_in_graph(scenario, "uvms-recorder");
}

std::size_t state_readers_in_graph(const Scenario& scenario) {
  const std::size_t graph =
      scenario.processes.empty()
          ? 1
          : recorders_in_graph(scenario) + processes_in_graph(scenario, "uvms-observer") +
                processes_in_graph(scenario, "uvms-controller");
  return graph + static_cast<std::size_t>(std::max(0, scenario.plant.extra_state_readers));
}

std::filesystem::path resolve_cyclone_config(const Scenario& scenario) {
  try {
    return resolve_data_path(scenario, scenario.dds.cyclone_config_file);
  } catch (const ConfigError&) {
    // The default name, not found where the scenario is: the file beside the profiles file.
    if (scenario.dds.cyclone_config_file != DdsConfig{}.cyclone_config_file) throw;
    std::filesystem::path beside;
    try {
      beside = resolve_data_path(scenario, scenario.dds.profiles_file).parent_path() /
               "cyclonedds.xml";
    } catch (const ConfigError&) {
    }
    std::error_code ec;
    if (!beside.empty() && std::filesystem::exists(beside, ec)) return beside;
    throw;
  }
}

std::filesystem::path resolve_data_path(const Scenario& scenario, const std::string& relative) {
  namespace fs = std::filesystem;
  const fs::path rel(relative);
  std::error_code ec;
  if (rel.is_absolute()) {
    if (fs::exists(rel, ec)) return rel;
    throw ConfigError("cannot find '" + relative + "'");
  }
  std::vector<fs::path> folders;
  if (!scenario.source_file.empty()) {
    const fs::path folder = scenario.source_file.parent_path();
    folders.push_back(folder.empty() ? fs::path(".") : folder);
    folders.push_back(folders.back().parent_path().empty() ? fs::path("..")
                                                           : folders.back().parent_path());
    // The grandparent: deploy/scenarios/x.yaml finds model/uvms_params.yaml at the root.
    folders.push_back(folders.back().parent_path().empty() ? fs::path("../..")
                                                           : folders.back().parent_path());
  }
  folders.push_back(installed_data_dir());
  for (const auto& folder : folders) {
    const fs::path candidate = folder / rel;
    if (fs::exists(candidate, ec)) return candidate;
  }
  std::string looked;
  for (const auto& folder : folders) {
    if (!looked.empty()) looked += ", ";
    looked += folder.string();
  }
  throw ConfigError("cannot find '" + relative + "' (looked in " + looked + ")");
}

}  // namespace uvms::config
