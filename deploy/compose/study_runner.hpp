#pragma once
// `uvms-compose study FILE`: runs a study (config/study.hpp) member by member and seed by seed,
// then renders its overlay figures and DIR/results.md with deploy/study_report.py.
//
// DIR/study.json (rewritten after every run, so an interrupted study keeps what it did):
// the study, the machine, and per member its runs {seed, dir, rc}; DIR/MEMBER/seed-S/ is each
// run's folder (summary.json, run.db, plots/, ...; plots/csv is removed, `uvms-bag export`
// regenerates it from run.db). kind compare: DIR/compare/ (compare.json, fig8_compare.png).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace uvms::compose {

struct StudyOptions {
  std::string file;
  std::string out;                   ///< default runs/NAME-TIMESTAMP
  std::vector<std::string> sets;     ///< scenario overrides of every member, after the study's
  std::vector<std::string> members;  ///< subset (default: all)
  std::optional<int> seeds;          ///< instead of the study's seeds
  std::optional<int> domain;
  bool resume = false;  ///< keep runs of DIR that completed
  bool quiet = false;   ///< no progress line in the runs
};

/// One `uvms-compose up`: scenario file, overrides, run folder, domain, quiet -> exit code.
using RunScenario =
    std::function<int(const std::string& scenario, const std::vector<std::string>& sets,
                      const std::string& out, std::optional<int> domain, bool quiet)>;

/// Validates every member's scenario first (exit 2 with one line per problem), then runs.
/// Returns 0 when every run completed and the report was written, 130/143 when interrupted,
/// 1 otherwise. Throws config::ConfigError for a bad study file.
int run_study(const StudyOptions& o, const RunScenario& run_scenario,
              const std::function<std::vector<std::string>(const std::string& scenario,
                                                           const std::vector<std::string>& sets)>&
                  validate_scenario);

}  // namespace uvms::compose
