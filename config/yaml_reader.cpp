#include "config/yaml_reader.hpp"

#include <sstream>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

namespace uvms::config {
namespace {

// True when `path` is `base` or lies inside it ("dds.domain" is inside "dds").
bool covers(std::string_view base, std::string_view path) {
  if (base.empty()) return true;
  if (!path.starts_with(base)) return false;
  return path.size() == base.size() || path[base.size()] == '.' || path[base.size()] == '[';
}

// "processes[0].command" -> "processes[0]"; "processes[0]" -> "processes"; "a" -> "".
std::string_view parent_of(std::string_view path) {
  const auto cut = path.find_last_of(".[");
  return cut == std::string_view::npos ? std::string_view{} : path.substr(0, cut);
}

std::string lowercase(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

ReadContext::ReadContext(std::string origin, std::vector<Override> overrides)
    : origin_(std::move(origin)), overrides_(std::move(overrides)) {}

void ReadContext::fail(std::string_view path, const YAML::Mark& mark,
                       std::string_view reason) const {
  const auto message = [&](std::string where) {
    where += ": ";
    if (!path.empty()) {
      where += path;
      where += ": ";
    }
    where += reason;
    return ConfigError(where);
  };
  const auto find_override = [&](auto&& matches) -> const Override* {
    // The last matching --set is the one whose value is in the tree.
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it) {
      if (matches(it->path)) return &*it;
    }
    return nullptr;
  };

  if (!path.empty()) {
    if (const Override* o = find_override([&](const std::string& p) { return covers(p, path); })) {
      throw message("--set " + o->text);
    }
  }
  if (mark.line >= 0) throw message(detail::cat(origin_, ":", std::to_string(mark.line + 1)));
  // No position: the node was created by an override below this path or its parent.
  const std::string_view parent = parent_of(path);
  if (const Override* o = find_override([&](const std::string& p) {
        return (!path.empty() && covers(path, p)) || covers(parent, p);
      })) {
    throw message("--set " + o->text);
  }
  throw message(origin_ + ":1");
}

SectionChecker::SectionChecker(const ReadContext& ctx, YAML::Node map, std::string path)
    : ctx_(ctx), map_(std::move(map)), path_(std::move(path)) {}

void SectionChecker::fail(std::initializer_list<PathElement> relative,
                          std::string_view reason) const {
  std::string path = path_;
  YAML::Node node = map_;
  YAML::Mark mark = path_.empty() ? kFirstLine : map_.Mark();
  bool found = true;
  for (const PathElement& element : relative) {
    if (element.is_index) {
      path = detail::join_index(path, element.index);
      if (found && node.IsSequence() && element.index < node.size()) {
        const YAML::Node child = node[element.index];
        mark = detail::mark_of(child, node);
        node = child;
      } else {
        found = false;
      }
    } else {
      path = detail::join_key(path, element.key);
      const auto entry =
          found && node.IsMap() ? detail::find_entry(node, element.key) : std::nullopt;
      if (entry) {
        mark = detail::mark_of(entry->second, entry->first);
        node = entry->second;
      } else {
        found = false;
      }
    }
  }
  ctx_.fail(path, mark, reason);
}

namespace detail {

std::string join_key(std::string_view path, std::string_view key) {
  std::string out(path);
  if (!out.empty()) out += '.';
  out += key;
  return out;
}

std::string join_index(std::string_view path, std::size_t index) {
  return std::string(path) + "[" + std::to_string(index) + "]";
}

std::string describe_node(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

YAML::Mark mark_of(const YAML::Node& value, const YAML::Node& key) {
  // yaml-cpp puts an empty value's mark on the following line; the key's is right.
  if (!value.IsNull() && value.Mark().line >= 0) return value.Mark();
  return key.Mark();
}

std::optional<std::pair<YAML::Node, YAML::Node>> find_entry(const YAML::Node& map,
                                                            std::string_view key) {
  for (const auto& entry : map) {
    if (entry.first.IsScalar() && entry.first.Scalar() == key) {
      return std::make_pair(entry.first, entry.second);
    }
  }
  return std::nullopt;
}

void check_keys(const ReadContext& ctx, const YAML::Node& map, std::string_view path,
                const std::vector<std::string_view>& known) {
  std::set<std::string> seen;
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) {
      ctx.fail(path, entry.first.Mark(),
               cat("expected a plain key, got ", describe_node(entry.first)));
    }
    const std::string& key = entry.first.Scalar();
    const std::string key_path = join_key(path, key);
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string reason = "unknown key";
      std::size_t best = 3;  // suggest only within edit distance 2
      std::string_view suggestion;
      for (const std::string_view candidate : known) {
        const std::size_t d = edit_distance(key, candidate);
        if (d < best && d < key.size()) {
          best = d;
          suggestion = candidate;
        }
      }
      if (!suggestion.empty()) reason += cat(" (did you mean '", suggestion, "'?)");
      ctx.fail(key_path, entry.first.Mark(), reason);
    }
    if (!seen.insert(key).second) ctx.fail(key_path, entry.first.Mark(), "duplicate key");
  }
}

std::optional<bool> parse_bool(std::string_view text) {
  // YAML 1.2 core schema only: yes/no/on/off are too easy to write by accident.
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

std::optional<double> parse_double(std::string_view text, bool& non_finite) {
  non_finite = false;
  std::string_view body = text;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) body.remove_prefix(1);
  const std::string lower = lowercase(body);
  if (lower == ".nan" || lower == ".inf" || lower == "nan" || lower == "inf" ||
      lower == "infinity") {
    non_finite = true;
    return std::nullopt;
  }
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text.front() == '-') return std::nullopt;
  }
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (end != text.data() + text.size()) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    // from_chars gives no value on overflow or underflow; strtod tells them apart.
    const std::string copy(text);
    value = std::strtod(copy.c_str(), nullptr);
    if (std::isinf(value)) {
      non_finite = true;
      return std::nullopt;
    }
    return value;
  }
  if (ec != std::errc()) return std::nullopt;
  return value;
}

}  // namespace detail

namespace {

// Refuses aliases (*name) before the document is built: a few lines of nested aliases expand
// to billions of nodes when the reader walks them (found by fuzzing: 4 GB and minutes for a
// 3 KB file). Scenario files never need them.
class NoAliases : public YAML::EventHandler {
 public:
  explicit NoAliases(const std::string& origin) : origin_(origin) {}
  void OnDocumentStart(const YAML::Mark& mark) override { line_ = std::max(mark.line, 0) + 1; }
  int document_line() const { return line_; }  ///< of the latest document's start
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    throw ConfigError(detail::cat(origin_, ":", std::to_string(std::max(mark.line, 0) + 1),
                                  ": YAML aliases (*name) are not supported; write the value out"));
  }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

 private:
  const std::string& origin_;
  int line_ = 1;
};

}  // namespace

YAML::Node parse_yaml_document(const std::string& text, const std::string& origin) {
  // One pass of events first (aliases refused, documents counted), then the node. Not
  // YAML::LoadAll: yaml-cpp 0.7 returns empty documents for ever after a stray ',' in block
  // context (jbeder/yaml-cpp#1040, fixed in 0.8 by #1319), and LoadAll collects them until
  // memory runs out (found by fuzzing). The second document ends it here.
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    NoAliases check(origin);
    int documents = 0;
    while (parser.HandleNextDocument(check)) {
      if (++documents > 1) {
        throw ConfigError(detail::cat(origin, ":", std::to_string(check.document_line()),
                                      ": expected a single YAML document, found another"));
      }
    }
    if (documents == 0) return YAML::Node(YAML::NodeType::Null);
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(detail::cat(origin, ":", std::to_string(std::max(e.mark.line, 0) + 1),
                                  ": malformed YAML: ", e.msg));
  }
}

}  // namespace uvms::config
