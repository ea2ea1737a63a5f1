#include "recorder/bag_tools.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <sstream>
#include <type_traits>

#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "dds/profiles.hpp"
#include "dds/fields.hpp"
#include "dds/topics.hpp"

extern char** environ;

namespace uvms::bag {

namespace {

using Clock = std::chrono::steady_clock;

template <class Spec>
using TypeOf = typename std::remove_cvref_t<Spec>::Type;

// Calls f(spec) with the catalogue entry of that topic; false if the catalogue has none.
template <class F>
bool with_spec(std::string_view topic, F&& f) {
  bool found = false;
  dds::for_each_topic([&](const auto& spec) {
    if (!found && spec.name == topic) {
      found = true;
      f(spec);
    }
  });
  return found;
}

// A recorded topic whose type is not the catalogue's cannot be decoded with it.
template <class Spec>
void check_type(const BagReader& bag, const TopicInfo& t, const Spec&) {
  const std::string_view known = msg::TypeTraits<TypeOf<Spec>>::kName;
  if (t.type != known) {
    throw InputError(bag.path().string() + ": topic " + t.name + " was recorded as type " + t.type +
                     ", this tool knows it as " + std::string(known));
  }
}

[[noreturn]] void bad_payload(const BagReader& bag, const TopicInfo& t, const Row& r) {
  throw InputError(bag.path().string() + ": topic " + t.name + " row " + std::to_string(r.id) +
                   ": payload (" + std::to_string(r.payload.size()) +
                   " bytes) does not deserialize as " + t.type);
}

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

std::string pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}
std::string rpad(const std::string& s, std::size_t width) {
  return s.size() < width ? std::string(width - s.size(), ' ') + s : s;
}

// The @key fields of a sample as "vehicle=0 instance=2".
template <class T>
std::string instance_of(const T& sample) {
  std::string key;
  const auto& keys = msg::TypeTraits<T>::kKeys;
  dds::for_each_column(sample, [&](const std::string& name, std::string_view v) {
    if (std::find(keys.begin(), keys.end(), name) != keys.end()) {
      if (!key.empty()) key += ' ';
      key += name;
      key += '=';
      key += v;
    }
  });
  return key;
}

}  // namespace

// ---- info ------------------------------------------------------------------------------

std::optional<std::string> scenario_name(const std::string& yaml) {
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("name:", 0) != 0) continue;  // top level only: no indentation
    std::string v = line.substr(5);
    if (const auto hash = v.find(" #"); hash != std::string::npos) v.erase(hash);
    const auto b = v.find_first_not_of(" \t");
    if (b == std::string::npos) return std::nullopt;
    const auto e = v.find_last_not_of(" \t\r");
    v = v.substr(b, e - b + 1);
    if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) {
      v = v.substr(1, v.size() - 2);
    }
    return v;
  }
  return std::nullopt;
}

BagSummary summarize(const BagReader& bag) {
  BagSummary s;
  s.path = bag.path().string();
  auto meta = bag.all_meta();
  auto take = [&](const char* key) {
    std::string v;
    if (auto it = meta.find(key); it != meta.end()) {
      v = it->second;
      meta.erase(it);
    }
    return v;
  };
  s.format = take("format");
  s.created_utc = take("created_utc");
  s.closed = take("closed") == "true";
  if (meta.count("scenario")) s.scenario = scenario_name(take("scenario"));
  s.meta = std::move(meta);

  std::map<std::int64_t, std::size_t> topic_index;
  for (const auto& t : bag.topics()) {
    topic_index[t.id] = s.topics.size();
    TopicSummary& ts = s.topics.emplace_back();
    ts.name = t.name;
    ts.type = t.type;
    ts.qos = t.qos;
  }
  // Per topic: writer GUID -> index into writers, and the sequence numbers seen per writer.
  std::vector<std::map<std::array<std::uint8_t, 16>, std::size_t>> writer_index(s.topics.size());
  std::vector<std::vector<std::vector<std::uint64_t>>> seqs(s.topics.size());
  bool any = false;
  bag.for_each(std::nullopt, [&](const Row& r) {
    const auto ti = topic_index.find(r.topic_id);
    if (ti == topic_index.end()) {
      throw BagError(s.path + ": is damaged: sample row " + std::to_string(r.id) +
                     " refers to no recorded topic");
    }
    TopicSummary& t = s.topics[ti->second];
    auto [wi, added] = writer_index[ti->second].try_emplace(r.writer, t.writers.size());
    if (added) {
      t.writers.emplace_back().guid = writer_hex(r.writer);
      seqs[ti->second].emplace_back();
    }
    seqs[ti->second][wi->second].push_back(r.seq);
    ++t.samples;
    t.payload_bytes += r.payload.size();
    s.first_ns = any ? std::min(s.first_ns, r.receive_ns) : r.receive_ns;
    s.last_ns = any ? std::max(s.last_ns, r.receive_ns) : r.receive_ns;
    any = true;
    return true;
  });
  for (std::size_t ti = 0; ti < s.topics.size(); ++ti) {
    TopicSummary& t = s.topics[ti];
    for (std::size_t wi = 0; wi < t.writers.size(); ++wi) {
      auto& v = seqs[ti][wi];
      WriterSummary& w = t.writers[wi];
      w.count = v.size();
      // Sequence number 0: the recording vendor does not expose it (Cyclone DDS); such rows
      // count, but have no gaps or duplicates to check.
      v.erase(std::remove(v.begin(), v.end(), std::uint64_t{0}), v.end());
      std::sort(v.begin(), v.end());
      const auto distinct = static_cast<std::uint64_t>(std::unique(v.begin(), v.end()) - v.begin());
      if (distinct > 0) {
        w.first_seq = v.front();
        w.last_seq = v[distinct - 1];
        w.gaps = (w.last_seq - w.first_seq + 1) - distinct;
        w.duplicates = v.size() - distinct;
      }
      t.gaps += w.gaps;
      t.duplicates += w.duplicates;
    }
    s.samples += t.samples;
    s.payload_bytes += t.payload_bytes;
  }
  s.duration_s = static_cast<double>(s.last_ns - s.first_ns) * 1e-9;
  std::error_code ec;
  s.file_bytes = std::filesystem::file_size(bag.path(), ec);
  const auto wal = std::filesystem::path(bag.path().string() + "-wal");
  if (const auto n = std::filesystem::file_size(wal, ec); !ec) s.file_bytes += n;
  return s;
}

std::string info_text(const BagSummary& s) {
  std::ostringstream o;
  o << "file:      " << s.path << '\n';
  o << "format:    " << s.format << '\n';
  o << "created:   " << s.created_utc << '\n';
  o << "closed:    "
    << (s.closed ? "yes (the recorder finished cleanly)"
                 : "NO (the recorder did not finish: crash, kill, or still recording)")
    << '\n';
  o << "scenario:  " << s.scenario.value_or("(none)") << '\n';
  o << "duration:  " << fixed(s.duration_s, 3) << " s (first to last sample received)\n";
  o << "samples:   " << s.samples << '\n';
  o << "size:      " << fixed(static_cast<double>(s.file_bytes) / 1e6, 2) << " MB file, "
    << fixed(static_cast<double>(s.payload_bytes) / 1e6, 2) << " MB payload\n";
  for (const auto& [k, v] : s.meta) {
    const bool short_value = v.size() <= 100 && v.find('\n') == std::string::npos;
    o << pad(k + ":", 10) << ' ' << (short_value ? v : "(" + std::to_string(v.size()) + " bytes)")
      << '\n';
  }
  o << '\n'
    << pad("topic", 16) << ' ' << pad("type", 16) << ' ' << pad("qos", 20) << ' '
    << rpad("samples", 9) << ' ' << rpad("writers", 7) << ' ' << rpad("gaps", 6) << ' '
    << rpad("dups", 6) << '\n';
  for (const auto& t : s.topics) {
    o << pad(t.name, 16) << ' ' << pad(t.type, 16) << ' ' << pad(t.qos, 20) << ' '
      << rpad(std::to_string(t.samples), 9) << ' ' << rpad(std::to_string(t.writers.size()), 7)
      << ' ' << rpad(std::to_string(t.gaps), 6) << ' ' << rpad(std::to_string(t.duplicates), 6)
      << '\n';
    for (const auto& w : t.writers) {
      o << "  writer " << w.guid << "  count " << w.count << "  seq " << w.first_seq << ".."
        << w.last_seq << "  gaps " << w.gaps << "  duplicates " << w.duplicates << '\n';
    }
  }
  return o.str();
}

std::string info_json(const BagSummary& s) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["file"] = s.path;
  j["format"] = s.format;
  j["created_utc"] = s.created_utc;
  j["closed"] = s.closed;
  j["scenario"] = s.scenario ? Json(*s.scenario) : Json(nullptr);
  j["first_ns"] = s.first_ns;
  j["last_ns"] = s.last_ns;
  j["duration_s"] = s.duration_s;
  j["samples"] = s.samples;
  j["payload_bytes"] = s.payload_bytes;
  j["file_bytes"] = s.file_bytes;
  j["meta"] = Json::object();
  for (const auto& [k, v] : s.meta) j["meta"][k] = v;
  j["topics"] = Json::array();
  for (const auto& t : s.topics) {
    Json jt;
    jt["name"] = t.name;
    jt["type"] = t.type;
    jt["qos"] = t.qos;
    jt["samples"] = t.samples;
    jt["payload_bytes"] = t.payload_bytes;
    jt["gaps"] = t.gaps;
    jt["duplicates"] = t.duplicates;
    jt["writers"] = Json::array();
    for (const auto& w : t.writers) {
      jt["writers"].push_back({{"guid", w.guid},
                               {"count", w.count},
                               {"first_seq", w.first_seq},
                               {"last_seq", w.last_seq},
                               {"gaps", w.gaps},
                               {"duplicates", w.duplicates}});
    }
    j["topics"].push_back(std::move(jt));
  }
  return j.dump(2) + "\n";
}

// ---- topic selection -------------------------------------------------------------------

std::vector<std::string> select_topics(const BagReader& bag,
                                       const std::vector<std::string>& wanted) {
  std::vector<std::string> out;
  if (wanted.empty()) {
    for (const auto& t : bag.topics()) out.push_back(t.name);
    return out;
  }
  for (const auto& w : wanted) {
    bag.topic(w);  // throws BagError naming the recorded topics
    if (std::find(out.begin(), out.end(), w) == out.end()) out.push_back(w);
  }
  return out;
}

bool in_catalogue(std::string_view topic) {
  return with_spec(topic, [](const auto&) {});
}

// ---- export ----------------------------------------------------------------------------

std::string csv_file_name(std::string_view topic) {
  std::string s(topic);
  std::replace(s.begin(), s.end(), '/', '_');
  return s + ".csv";
}

namespace {

// A field's text as one CSV cell: strings (printed quoted by fields.hpp) lose their quotes,
// and any cell with a separator or quote is quoted RFC 4180 style.
void append_cell(std::string& line, std::string_view text) {
  if (text.size() >= 2 && text.front() == '"' && text.back() == '"') {
    text = text.substr(1, text.size() - 2);
  }
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    line += text;
    return;
  }
  line += '"';
  for (char c : text) {
    if (c == '"') line += '"';
    line += c;
  }
  line += '"';
}

template <class T>
std::uint64_t export_topic(const BagReader& bag, const TopicInfo& t,
                           const std::filesystem::path& file) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(file.string() + ": cannot create: " + std::strerror(errno));
  T sample{};
  std::string line = "recv_ns,source_ns,writer_seq";
  dds::for_each_column(sample, [&](const std::string& name, std::string_view) {
    line += ',';
    line += name;
  });
  line += '\n';
  out.write(line.data(), static_cast<std::streamsize>(line.size()));
  std::uint64_t rows = 0;
  bag.for_each(t.id, [&](const Row& r) {
    if (!dds::deserialize(r.payload.data(), r.payload.size(), sample)) bad_payload(bag, t, r);
    line = std::to_string(r.receive_ns);
    line += ',';
    line += std::to_string(r.source_ns);
    line += ',';
    line += std::to_string(r.seq);
    dds::for_each_column(sample, [&](const std::string&, std::string_view v) {
      line += ',';
      append_cell(line, v);
    });
    line += '\n';
    out.write(line.data(), static_cast<std::streamsize>(line.size()));
    ++rows;
    return true;
  });
  out.close();
  if (!out) throw std::runtime_error(file.string() + ": write failed");
  return rows;
}

}  // namespace

ExportResult export_csv(const BagReader& bag, const std::filesystem::path& dir,
                        const std::vector<std::string>& topics) {
  const auto names = select_topics(bag, topics);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create: " + ec.message());
  ExportResult result;
  for (const auto& name : names) {
    const TopicInfo& t = bag.topic(name);
    ExportedTopic e;
    e.topic = name;
    e.file = dir / csv_file_name(name);
    const bool known = with_spec(name, [&](const auto& spec) {
      check_type(bag, t, spec);
      e.rows = export_topic<TypeOf<decltype(spec)>>(bag, t, e.file);
    });
    if (!known) {
      if (!topics.empty()) {
        throw InputError(bag.path().string() + ": topic " + name + " (type " + t.type +
                         ") is not in the topic catalogue: cannot decode it");
      }
      result.skipped.push_back(name);
      continue;
    }
    result.topics.push_back(std::move(e));
  }
  return result;
}

// ---- diff ------------------------------------------------------------------------------

bool DiffResult::identical() const {
  return std::all_of(topics.begin(), topics.end(),
                     [](const TopicDiff& d) { return d.kind == TopicDiff::Kind::kIdentical; });
}

std::string DiffResult::text() const {
  std::string out;
  for (const auto& d : topics) out += d.report;
  return out;
}

namespace {

// The samples of one topic in one file: payloads and instance keys, in recording order.
struct Side {
  std::vector<std::vector<std::uint8_t>> payloads;
  std::vector<std::string> instances;
};

template <class T>
Side load_side(const BagReader& bag, const TopicInfo& t) {
  Side s;
  T sample{};
  bag.for_each(t.id, [&](const Row& r) {
    if (!dds::deserialize(r.payload.data(), r.payload.size(), sample)) bad_payload(bag, t, r);
    s.instances.push_back(instance_of(sample));
    s.payloads.push_back(r.payload);
    return true;
  });
  return s;
}

Side load_raw(const BagReader& bag, const TopicInfo& t) {
  Side s;
  bag.for_each(t.id, [&](const Row& r) {
    s.instances.emplace_back();
    s.payloads.push_back(r.payload);
    return true;
  });
  return s;
}

std::vector<std::pair<std::string, std::string>> lines_of(const std::string& formatted) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(formatted);
  std::string line;
  while (std::getline(in, line)) {
    const auto c = line.find(": ");
    out.emplace_back(line.substr(0, c), c == std::string::npos ? "" : line.substr(c + 2));
  }
  return out;
}

// Fields that hold wall-clock measurements, not results: never compared (a lockstep run is
// deterministic in everything else). Health is excluded as a whole (kDiffExcludedTopic).
template <class T>
void clear_wall_clock(T&) {}
template <>
void clear_wall_clock<uvms::Gains>(uvms::Gains& g) {
  g.solve_time_ms(0.0);
}

// Equal payloads, or (serialised padding may differ, wall-clock fields are ignored) equal
// field values.
template <class T>
bool same_sample(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  if (a == b) return true;
  if constexpr (std::is_void_v<T>) {
    return false;
  } else {
    T sa{}, sb{};
    if (!dds::deserialize(a.data(), a.size(), sa) || !dds::deserialize(b.data(), b.size(), sb)) {
      return false;
    }
    clear_wall_clock(sa);
    clear_wall_clock(sb);
    return dds::format_sample(sa) == dds::format_sample(sb);
  }
}

// T = void: a type outside the catalogue, compared as bytes.
template <class T>
TopicDiff compare_topic(const std::string& name, const Side& a, const Side& b) {
  TopicDiff d;
  d.topic = name;
  d.samples_a = a.payloads.size();
  d.samples_b = b.payloads.size();
  // Positions of each instance's samples, so interleaving across writers does not matter.
  std::map<std::string, std::vector<std::size_t>> ia, ib;
  for (std::size_t i = 0; i < a.instances.size(); ++i) ia[a.instances[i]].push_back(i);
  for (std::size_t i = 0; i < b.instances.size(); ++i) ib[b.instances[i]].push_back(i);
  std::map<std::string, int> keys;
  for (const auto& [k, v] : ia) keys[k] = 0;
  for (const auto& [k, v] : ib) keys[k] = 0;
  static const std::vector<std::size_t> kNone;

  // The first difference: the lowest position (in A where the sample exists there).
  struct Found {
    std::size_t order = 0;
    std::optional<std::size_t> pa, pb;
    std::string instance;
  };
  std::optional<Found> first;
  for (const auto& [key, unused] : keys) {
    const auto ita = ia.find(key);
    const auto itb = ib.find(key);
    const auto& ga = ita == ia.end() ? kNone : ita->second;
    const auto& gb = itb == ib.end() ? kNone : itb->second;
    const std::size_t n = std::max(ga.size(), gb.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (i < ga.size() && i < gb.size() && same_sample<T>(a.payloads[ga[i]], b.payloads[gb[i]])) {
        continue;
      }
      Found f;
      f.order = i < ga.size() ? ga[i] : gb[i];
      f.instance = key;
      if (i < ga.size()) f.pa = ga[i];
      if (i < gb.size()) f.pb = gb[i];
      if (!first || f.order < first->order) first = f;
      break;
    }
  }
  const std::string inst = first && !first->instance.empty() ? "instance " + first->instance : "";
  if (!first) {
    d.kind = TopicDiff::Kind::kIdentical;
    d.report = name + ": identical (" + std::to_string(d.samples_a) + " samples)\n";
    return d;
  }
  d.kind = TopicDiff::Kind::kDiffers;
  d.instance = first->instance;
  d.index = first->pa ? *first->pa : *first->pb;
  if (!first->pa || !first->pb) {
    const char* side = first->pa ? "A" : "B";
    d.report = name + ": A has " + std::to_string(d.samples_a) + " samples, B has " +
               std::to_string(d.samples_b) + "; index " + std::to_string(*d.index) +
               (inst.empty() ? "" : " (" + inst + ")") + " is only in " + side + "\n";
    return d;
  }
  d.report = name + ": first difference at index " + std::to_string(*first->pa);
  if (*first->pb != *first->pa) d.report += " (index " + std::to_string(*first->pb) + " in B)";
  if (!inst.empty()) d.report += ", " + inst;
  if constexpr (std::is_void_v<T>) {
    d.report += ": payloads differ (type not in the catalogue)\n";
  } else {
    T sa{}, sb{};
    const auto& pa = a.payloads[*first->pa];
    const auto& pb = b.payloads[*first->pb];
    dds::deserialize(pa.data(), pa.size(), sa);  // both deserialized in load_side
    dds::deserialize(pb.data(), pb.size(), sb);
    clear_wall_clock(sa);
    clear_wall_clock(sb);
    const auto la = lines_of(dds::format_sample(sa));
    const auto lb = lines_of(dds::format_sample(sb));
    std::string detail;
    for (std::size_t i = 0; i < la.size() && i < lb.size(); ++i) {
      if (la[i].second == lb[i].second) continue;
      d.fields.push_back(la[i].first);
      detail += "  A " + la[i].first + ": " + la[i].second + "\n";
      detail += "  B " + lb[i].first + ": " + lb[i].second + "\n";
    }
    d.report += ": " + std::to_string(d.fields.size()) + " field" +
                (d.fields.size() == 1 ? "" : "s") + " differ" + (d.fields.size() == 1 ? "s" : "") +
                "\n" + detail;
  }
  return d;
}

}  // namespace

DiffResult diff(const BagReader& a, const BagReader& b, const std::vector<std::string>& topics) {
  auto has = [](const BagReader& bag, const std::string& name) {
    const auto& ts = bag.topics();
    return std::any_of(ts.begin(), ts.end(), [&](const TopicInfo& t) { return t.name == name; });
  };
  std::vector<std::string> names;
  if (topics.empty()) {
    for (const BagReader* bag : {&a, &b}) {
      for (const auto& t : bag->topics()) {
        if (t.name != kDiffExcludedTopic &&
            std::find(names.begin(), names.end(), t.name) == names.end()) {
          names.push_back(t.name);
        }
      }
    }
  } else {
    for (const auto& n : topics) {
      if (!has(a, n) && !has(b, n)) {
        throw InputError(a.path().string() + ", " + b.path().string() + ": no topic '" + n +
                         "' in either recording");
      }
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
  }
  DiffResult result;
  for (const auto& name : names) {
    if (!has(a, name) || !has(b, name)) {
      const bool in_a = has(a, name);
      const BagReader& bag = in_a ? a : b;
      TopicDiff d;
      d.topic = name;
      d.kind = in_a ? TopicDiff::Kind::kOnlyInA : TopicDiff::Kind::kOnlyInB;
      const std::uint64_t n = bag.count(bag.topic(name).id);
      (in_a ? d.samples_a : d.samples_b) = n;
      d.report = name + ": only in " + (in_a ? "A" : "B") + " (" + bag.path().string() + ", " +
                 std::to_string(n) + " samples)\n";
      result.topics.push_back(std::move(d));
      continue;
    }
    const TopicInfo& ta = a.topic(name);
    const TopicInfo& tb = b.topic(name);
    if (ta.type != tb.type) {
      TopicDiff& d = result.topics.emplace_back();
      d.topic = name;
      d.kind = TopicDiff::Kind::kDiffers;
      d.samples_a = a.count(ta.id);
      d.samples_b = b.count(tb.id);
      d.report = name + ": type " + ta.type + " in A, " + tb.type + " in B\n";
      continue;
    }
    bool known = with_spec(name, [&](const auto& spec) {
      using T = TypeOf<decltype(spec)>;
      check_type(a, ta, spec);
      result.topics.push_back(compare_topic<T>(name, load_side<T>(a, ta), load_side<T>(b, tb)));
    });
    if (!known)
      result.topics.push_back(compare_topic<void>(name, load_raw(a, ta), load_raw(b, tb)));
  }
  return result;
}

// ---- play ------------------------------------------------------------------------------

void StopToken::request() {
  {
    std::lock_guard lk(m_);
    stop_ = true;
  }
  cv_.notify_all();
}

bool StopToken::requested() const {
  std::lock_guard lk(m_);
  return stop_;
}

bool StopToken::wait_until(Clock::time_point t) const {
  std::unique_lock lk(m_);
  return cv_.wait_until(lk, t, [&] { return stop_; });
}

namespace {

// One topic's writer, type-erased so the play loop can interleave topics.
class TopicPlayer {
 public:
  virtual ~TopicPlayer() = default;
  virtual bool load(const Row& r) = 0;  ///< deserializes r into the next sample to write
  virtual bool write() = 0;
  virtual std::size_t matched() const = 0;
  virtual dds::WaitResult wait_readers(std::chrono::nanoseconds timeout) = 0;
  virtual bool wait_acknowledged(std::chrono::nanoseconds timeout) = 0;
  virtual std::uint64_t failed() const = 0;
  virtual std::string instance() const = 0;  ///< key fields of the loaded sample

  const TopicInfo* topic = nullptr;
  bool deep_history = true;  ///< see kDeepHistoryWriter
  std::uint64_t since_ack = 0;
  std::set<std::string> unacked;  ///< shallow history: instances written since the last ack
};

template <class T>
class TypedPlayer final : public TopicPlayer {
 public:
  TypedPlayer(dds::Participant& p, const dds::TopicSpec<T>& spec) : writer_(p, spec) {}
  bool load(const Row& r) override {
    return dds::deserialize(r.payload.data(), r.payload.size(), sample_);
  }
  bool write() override { return writer_.write(sample_); }
  std::size_t matched() const override { return writer_.matched_readers(); }
  dds::WaitResult wait_readers(std::chrono::nanoseconds timeout) override {
    return writer_.wait_for_readers(1, timeout);
  }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return writer_.wait_for_acknowledgments(timeout);
  }
  std::uint64_t failed() const override { return writer_.failed(); }
  std::string instance() const override { return instance_of(sample_); }

 private:
  dds::Writer<T> writer_;
  T sample_{};
};

// The 1 kHz streams' writer keeps 1000 samples per instance: at --rate 0 it waits for
// acknowledgements every ack_every samples. Every other writer profile (latched) keeps 1 per
// instance, so a sample must be acknowledged before the next one of its instance replaces it
// (each such wait lasts up to the writer's heartbeat period, 100 ms).
constexpr std::string_view kDeepHistoryWriter = "stream_writer";

// Waits (in slices, so a stop request is seen) until p's readers acknowledged everything.
void wait_acked(TopicPlayer& p, const StopToken& stop, std::chrono::seconds limit) {
  const auto deadline = Clock::now() + limit;
  while (!stop.requested() && Clock::now() < deadline) {
    if (p.wait_acknowledged(std::chrono::milliseconds(100))) break;
  }
  p.since_ack = 0;
  p.unacked.clear();
}

// A late player plays recorded gaps at this fraction until it is back on schedule.
constexpr double kCatchUp = 0.75;

// Sleeps until t, the last stretch spinning: a timer wake-up alone is often 100 us late or more.
// True if stopped.
bool sleep_until(Clock::time_point t, const StopToken& stop) {
  constexpr auto kSpin = std::chrono::microseconds(150);
  if (t - Clock::now() > kSpin && stop.wait_until(t - kSpin)) return true;
  while (Clock::now() < t) {
  }
  return false;
}

}  // namespace

PlayResult play(const BagReader& bag, const PlayOptions& o, const StopToken& stop) {
  if (!(o.rate >= 0)) throw InputError("--rate " + std::to_string(o.rate) + ": must be >= 0");
  PlayResult result;
  const auto names = select_topics(bag, o.topics);
  dds::Participant participant({.domain = o.domain,
                                .vendor = o.vendor,
                                .profiles_file = o.profiles_file,
                                .cyclone_config_file = o.cyclone_config_file,
                                .name = "uvms-bag play",
                                .user_data = dds::to_user_data({"", "replay"}),
                                .security_dir = o.security_dir,
                                .security_identity = "replay",
                                .network = dds::default_network()});
  std::map<std::int64_t, std::unique_ptr<TopicPlayer>> players;
  for (const auto& name : names) {
    const TopicInfo& t = bag.topic(name);
    const bool known = with_spec(name, [&](const auto& spec) {
      using T = TypeOf<decltype(spec)>;
      check_type(bag, t, spec);
      auto p = std::make_unique<TypedPlayer<T>>(participant, spec);
      p->topic = &t;
      p->deep_history = spec.writer_profile == kDeepHistoryWriter;
      players[t.id] = std::move(p);
    });
    if (!known) {
      if (!o.topics.empty()) {
        throw InputError(bag.path().string() + ": topic " + name + " (type " + t.type +
                         ") is not in the topic catalogue: cannot publish it");
      }
      result.skipped.push_back(name);
    }
  }
  if (players.empty()) return result;

  // Readers started before the play (a recorder) should get every sample: wait for them.
  const auto ready_by = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(o.wait_readers_s));
  for (auto& [id, p] : players) {
    while (p->matched() == 0 && !stop.requested() && Clock::now() < ready_by) {
      p->wait_readers(
          std::min<Clock::duration>(std::chrono::milliseconds(100), ready_by - Clock::now()));
    }
  }

  const auto t_start = Clock::now();
  auto next_progress = t_start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(o.progress_every_s));
  const auto start_ns = static_cast<std::int64_t>(o.start_s * 1e9);
  std::optional<std::int64_t> first_ns;  // first recorded sample of the selected topics
  do {
    std::optional<std::int64_t> origin_ns;  // the recorded time played at origin
    Clock::time_point origin, prev_write;
    std::int64_t prev_ns = 0;  // the recorded time of the previous sample written
    std::uint64_t pass_samples = 0;
    bag.for_each(std::nullopt, [&](const Row& r) {
      if (stop.requested()) return false;
      const auto it = players.find(r.topic_id);
      if (it == players.end()) return true;
      TopicPlayer& p = *it->second;
      if (!first_ns) first_ns = r.receive_ns;
      if (r.receive_ns < *first_ns + start_ns) return true;
      if (!p.load(r)) bad_payload(bag, *p.topic, r);
      if (o.rate > 0) {
        if (!origin_ns) {
          origin_ns = r.receive_ns;
          origin = Clock::now();
          prev_ns = r.receive_ns;
          prev_write = origin;
        }
        const auto at = [&](std::int64_t recorded_ns, double scale) {
          return std::chrono::nanoseconds(static_cast<std::int64_t>(
              static_cast<double>(std::max<std::int64_t>(0, recorded_ns)) * scale / o.rate));
        };
        // On schedule (origin + recorded offset), but after a stall never closer to the
        // previous sample than kCatchUp of the recorded gap: a late player catches up
        // gradually instead of bursting, so inter-sample timing stays close everywhere.
        const auto due = std::max(origin + at(r.receive_ns - *origin_ns, 1.0),
                                  prev_write + at(r.receive_ns - prev_ns, kCatchUp));
        if (sleep_until(due, stop)) return false;
        prev_ns = r.receive_ns;
        prev_write = Clock::now();
      }
      if (o.rate == 0 && !p.deep_history) {
        auto key = p.instance();
        if (p.unacked.count(key)) wait_acked(p, stop, std::chrono::seconds(10));
        p.unacked.insert(std::move(key));
      }
      p.write();
      ++result.samples;
      ++pass_samples;
      if (o.rate == 0 && p.deep_history &&
          ++p.since_ack >= std::max<std::uint64_t>(1, o.ack_every)) {
        wait_acked(p, stop, std::chrono::seconds(10));
      }
      if (o.progress && Clock::now() >= next_progress) {
        *o.progress << "uvms-bag: play: "
                    << fixed(static_cast<double>(r.receive_ns - *first_ns) * 1e-9, 1)
                    << " s into the recording, " << result.samples << " samples sent" << std::endl;
        next_progress += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(o.progress_every_s));
      }
      return true;
    });
    if (!stop.requested()) ++result.loops;
    if (pass_samples == 0) break;  // nothing after --start: looping would spin
  } while (o.loop && !stop.requested());

  // Deliver what is still in the writers' histories before they go away.
  for (auto& [id, p] : players) wait_acked(*p, stop, std::chrono::seconds(5));
  result.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  result.stopped = stop.requested();
  for (auto& [id, p] : players) result.failed += p->failed();
  return result;
}

// ---- plot ------------------------------------------------------------------------------

std::filesystem::path default_plot_script() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share/uvms/plots.py";
    if (std::filesystem::exists(installed)) return installed;
  }
  return std::filesystem::path(UVMS_SOURCE_DIR) / "recorder/plots.py";
}

void plot(const BagReader& bag, const std::filesystem::path& out,
          const std::filesystem::path& script, const std::filesystem::path& python) {
  if (!std::filesystem::is_regular_file(script)) {
    throw std::runtime_error(script.string() +
                             ": plot script not found (not installed and not in the source "
                             "tree yet)");
  }
  const auto csv = out / "csv";
  export_csv(bag, csv);
  std::vector<std::string> argv{python.string(), script.string(), csv.string(), out.string()};
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);  // the caller may block SIGINT; the script should not
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, python.c_str(), nullptr, &attr, args.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error(python.string() + ": cannot run: " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  throw std::runtime_error(script.string() + ": failed (" +
                           (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                              : "signal " + std::to_string(WTERMSIG(status))) +
                           ")");
}

}  // namespace uvms::bag
