#pragma once
// A study file (deploy/studies/*.yaml): one of the paper's comparisons as a list of members run
// over several seeds on one scenario, read as strictly as a scenario (unknown keys are errors
// with FILE:LINE). `uvms-compose study FILE --out DIR` runs it (DESIGN.md section 8).
//
//   kind: runs     each member is a full `uvms-compose up` run of the scenario with the study's
//                  and the member's overrides and `seed=S`, for S = seed_start .. seed_start +
//                  seeds - 1 (the seed draws the signs of the 15 % uncertainty and seeds the
//                  optimiser);
//   kind: compare  each member is an optimiser algorithm (its name), all run by one
//                  `uvms-optimizer compare` on the same snapshots, `seeds` repeats each.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "config/schema.hpp"

namespace uvms::config {

class SectionChecker;

enum class StudyKind { kRuns, kCompare };

template <>
struct EnumTraits<StudyKind> {
  static constexpr std::array<std::string_view, 2> kNames{"runs", "compare"};
};

/// One entry of `members:`.
struct StudyMember {
  std::string name{};              ///< folder name and legend key: 1-31 of a-z 0-9 _ -
  std::string label{};             ///< legend text; empty = name
  std::vector<std::string> set{};  ///< `key.path=value` overrides after the study's own
  std::string paper{};             ///< what the paper reports for this member

  bool operator==(const StudyMember&) const = default;
};

template <class Archive>
void Visit(Archive& a, StudyMember& s) {
  a.Field("name", s.name,
          {.help = "member name (folder, legend): 1-31 of a-z 0-9 _ -", .required = true});
  a.Field("label", s.label, {.help = "legend text (default: the name)"});
  a.Field("set", s.set, {.help = "key.path=value overrides of this member (after the study's)"});
  a.Field("paper", s.paper, {.help = "what the paper reports for this member"});
}

void Validate(SectionChecker& c, const StudyMember& s);

/// The whole study file.
struct Study {
  std::string name{};
  std::string title{};
  std::string figures{};  ///< the paper's figures this study regenerates, e.g. "Fig. 7"
  StudyKind kind = StudyKind::kRuns;
  std::string scenario{};  ///< relative to the study file's folder (or absolute)
  int seeds = 5;
  std::uint64_t seed_start = 1;
  std::vector<std::string> set{};  ///< overrides of every member
  std::vector<StudyMember> members{};
  std::string detail_member{};  ///< kind runs: member whose own plots are copied (Figs. 12-14)
  std::string paper{};          ///< the paper's claim for the study as a whole

  std::filesystem::path source_file{};  ///< set by load_study (absolute)

  bool operator==(const Study&) const = default;
};

template <class Archive>
void Visit(Archive& a, Study& s) {
  a.Field("name", s.name, {.help = "study name", .required = true});
  a.Field("title", s.title, {.help = "heading of the results"});
  a.Field("figures", s.figures, {.help = "the paper's figures it regenerates"});
  a.Field("kind", s.kind,
          {.help = "runs: uvms-compose up per member and seed; compare: uvms-optimizer compare"});
  a.Field("scenario", s.scenario,
          {.help = "scenario file, relative to the study file", .required = true});
  a.Field("seeds", s.seeds, {.min = 1, .max = 100, .help = "seeds per member (compare: repeats)"});
  a.Field("seed_start", s.seed_start, {.min = 1, .help = "first scenario seed"});
  a.Field("set", s.set, {.help = "key.path=value overrides of every member"});
  a.Field("members", s.members, {.help = "what is compared", .required = true});
  a.Field("detail_member", s.detail_member,
          {.help = "member whose per-run figures are kept (runs)"});
  a.Field("paper", s.paper, {.help = "the paper's claim for the study"});
}

/// Unique member names, at least one member, a known detail_member, compare members naming
/// optimiser algorithms.
void Validate(SectionChecker& c, const Study& s);

/// Reads and validates a study file; `--set`-style overrides apply to the study document
/// itself (e.g. `seeds=2`). Throws ConfigError (`FILE: cannot open study file`,
/// `FILE:LINE: KEY: REASON`).
Study load_study(const std::filesystem::path& file, const std::vector<std::string>& sets = {});

/// The scenario file of a study, resolved against the study file's folder.
std::filesystem::path study_scenario_path(const Study& s);

}  // namespace uvms::config
