#include "config/study.hpp"

#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include "config/loader.hpp"
#include "config/optimizer_section.hpp"
#include "config/scenario.hpp"
#include "config/yaml_reader.hpp"

namespace uvms::config {

namespace {
bool valid_member_name(const std::string& n) {
  if (n.empty() || n.size() > kMaxProcessNameLength) return false;
  for (char ch : n) {
    if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-'))
      return false;
  }
  return true;
}
}  // namespace

void Validate(SectionChecker& c, const StudyMember& s) {
  if (!valid_member_name(s.name)) {
    c.fail({"name"}, detail::cat("'", s.name, "' is not a valid member name (use 1-",
                                 std::to_string(kMaxProcessNameLength),
                                 " characters from a-z, 0-9, _ and -)"));
  }
}

void Validate(SectionChecker& c, const Study& s) {
  if (s.members.empty()) c.fail({"members"}, "a study needs at least one member");
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < s.members.size(); ++i) {
    const auto& m = s.members[i];
    if (!seen.emplace(m.name, i).second) {
      c.fail({"members", i, "name"}, "duplicate member name '" + m.name + "'");
    }
    if (s.kind == StudyKind::kCompare) {
      const auto a = parse_enum<OptAlgorithm>(m.name);
      if (!a) {
        c.fail({"members", i, "name"}, "'" + m.name + "' is not an optimiser (expected one of " +
                                           enum_choices<OptAlgorithm>(", ") + ")");
      }
      if (*a == OptAlgorithm::kReference) {
        c.fail(
            {"members", i, "name"},
            "reference always runs in a compare study (it is the ratios' yardstick); leave it out");
      }
      if (!m.set.empty()) {
        c.fail({"members", i, "set"},
               "compare members share one run: put overrides in the study's set");
      }
    }
  }
  if (!s.detail_member.empty() && !seen.contains(s.detail_member)) {
    c.fail({"detail_member"}, "'" + s.detail_member + "' is not one of the members");
  }
}

Study load_study(const std::filesystem::path& file, const std::vector<std::string>& sets) {
  std::error_code ec;
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file, ec)) {
    throw ConfigError(file.string() + ": cannot open study file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  Study s = read_section_yaml<Study>(text.str(), file.string(), sets);
  const std::filesystem::path absolute = std::filesystem::absolute(file, ec);
  s.source_file = ec ? file : absolute.lexically_normal();
  return s;
}

std::filesystem::path study_scenario_path(const Study& s) {
  const std::filesystem::path p(s.scenario);
  if (p.is_absolute() || s.source_file.empty()) return p;
  return (s.source_file.parent_path() / p).lexically_normal();
}

}  // namespace uvms::config
