// uvms-sim: runs a scenario in one process with the in-process harness (no DDS) and writes
// the run's figures as JSON: the quick way to try a law or a gain change.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "config/loader.hpp"
#include "config/metrics.hpp"
#include "sim/simulation.hpp"

namespace {
std::vector<double> to_vec(const uvms::sim::Vec12& v) { return {v.data(), v.data() + 12}; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"uvms-sim: run a scenario in-process (lockstep harness, no DDS)", "uvms-sim"};
  std::string scenario, out, trace;
  std::vector<std::string> sets;
  app.add_option("--scenario", scenario, "scenario YAML file")->required();
  app.add_option("--set", sets, "override a scenario key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--out", out, "write the figures as JSON here (default: stdout)");
  app.add_option("--trace", trace, "write a CSV of t, ee error, ee and path (every 10 ms)");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto s = uvms::config::load_scenario(scenario, sets);
    uvms::sim::Simulation sim(s);
    std::ofstream csv;
    if (!trace.empty()) {
      csv.open(trace);
      csv << "t_s,ee_error_m,ee_x,ee_y,ee_z,path_x,path_y,path_z,saturated\n";
    }
    const auto t0 = std::chrono::steady_clock::now();
    sim.run([&](const uvms::sim::StepView& v) {
      if (csv.is_open() && v.k % 10 == 0) {
        const auto& e = v.state->ee_position;
        const auto& d = v.reference->ee_d;
        csv << static_cast<double>(v.k) * sim.dt() << ',' << v.ee_error << ',' << e.x() << ','
            << e.y() << ',' << e.z() << ',' << d.x() << ',' << d.y() << ',' << d.z() << ','
            << (v.command->saturated ? 1 : 0) << '\n';
      }
    });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto r = sim.summary();
    nlohmann::json j;
    j["scenario"] = s.name;
    j["law"] = std::string(uvms::config::enum_name(s.controller.law));
    j["clock"] = "lockstep (in-process)";
    j["seed"] = s.seed;
    j["steps"] = r.steps;
    j["sim_duration_s"] = r.sim_duration_s;
    j["wall_s"] = wall;
    j["real_time_factor"] = r.sim_duration_s / wall;
    j["ee_error_rms_m"] = r.ee_error_rms_m;
    j["ee_error_final_m"] = r.ee_error_final_m;
    j["ee_error_max_m"] = r.ee_error_max_m;
    j["ee_error_max_after_step_m"] = r.ee_error_max_after_step_m;
    j["tau_max_abs"] = to_vec(r.tau_max_abs);
    j["tau_limit_violations"] = r.tau_limit_violations;
    j["saturated_steps"] = r.saturated_steps;
    j["hinf_torque_share"] = {{"p50", r.hinf_share_p50}, {"p99", r.hinf_share_p99},
                              {"max", r.hinf_share_max}};
    j["estimate_error_rms"] = to_vec(r.estimate_error_rms);
    j["static_torque_margin_min"] = r.static_torque_margin_min;
    j["static_torque_margin_joint"] = r.static_torque_margin_joint + 1;
    j["gamma"] = r.gamma;
    j["gains_updates"] = r.gains_updates;
    j["optimizer_solves"] = r.optimizer_solves;
    j["optimizer_evals"] = r.optimizer_evals;
    if (out.empty()) {
      std::cout << j.dump(2) << "\n";
    } else {
      uvms::config::write_json_atomically(out, j);
    }
    return 0;
  } catch (const uvms::config::ConfigError& e) {
    std::fprintf(stderr, "uvms-sim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-sim: %s\n", e.what());
    return 1;
  }
}
