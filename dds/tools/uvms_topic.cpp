// uvms-topic: list, echo and measure the rate of live UVMS topics.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "dds/fields.hpp"
#include "dds/profiles.hpp"
#include "dds/signals.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;

namespace {

struct Options {
  std::optional<int> domain;
  std::string profiles;
  std::string vendor;  // empty: ud::default_vendor()
  std::string cyclone_config;
  std::string security_dir;  // DDS Security: the read-only identity "topic" of this folder
  std::string topic;
  long count = 0;        // 0 = until Ctrl-C
  double window_s = 1.0;
  double discovery_s = 2.0;
  bool all = false;
};

int resolve_domain(const std::optional<int>& cli) {
  if (cli) return *cli;
  if (const char* env = std::getenv("UVMS_DOMAIN"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long d = std::strtol(env, &end, 10);
    if (*end != '\0' || d < 0 || d > 232) {
      throw std::runtime_error(std::string("UVMS_DOMAIN='") + env +
                               "': expected an integer in [0, 232]");
    }
    return static_cast<int>(d);
  }
  return 0;
}

ud::Participant::Options participant_options(const Options& o, bool track) {
  return {.domain = resolve_domain(o.domain),
          .vendor = o.vendor.empty() ? ud::default_vendor() : *ud::parse_vendor(o.vendor),
          .profiles_file = o.profiles.empty() ? ud::default_profiles_file()
                                              : std::filesystem::path(o.profiles),
          .cyclone_config_file = o.cyclone_config.empty()
                                     ? ud::default_cyclone_config_file()
                                     : std::filesystem::path(o.cyclone_config),
          .name = "uvms-topic",
          .track_discovery = track,
          .user_data = ud::to_user_data({"", "topic"}),
          .security_dir = o.security_dir,
          .security_identity = "topic",
          .network = ud::default_network()};
}

// Calls f(spec) with the catalogue entry named `name`; false if there is none.
template <class F>
bool with_topic(const std::string& name, F&& f) {
  bool found = false;
  ud::for_each_topic([&](const auto& spec) {
    if (spec.name == name) {
      found = true;
      f(spec);
    }
  });
  return found;
}

std::string known_topics() {
  std::string s;
  ud::for_each_topic([&](const auto& spec) {
    if (!s.empty()) s += ", ";
    s += spec.name;
  });
  return s;
}

int cmd_list(const Options& o, ud::Participant& p) {
  std::this_thread::sleep_for(std::chrono::duration<double>(o.discovery_s));
  const auto found = p.discovered_topics();
  std::map<std::string, ud::Participant::DiscoveredTopic> by_name;
  for (const auto& t : found) by_name[t.name] = t;
  std::printf("%-18s %-16s %7s %7s\n", "topic", "type", "writers", "readers");
  ud::for_each_topic([&](const auto& spec) {
    const std::string name(spec.name);
    const auto it = by_name.find(name);
    const int w = it == by_name.end() ? 0 : it->second.writers;
    const int r = it == by_name.end() ? 0 : it->second.readers;
    if (w + r > 0 || o.all) {
      std::printf("%-18s %-16s %7d %7d\n", name.c_str(),
                  std::string(uvms::msg::TypeTraits<typename std::remove_cvref_t<
                                  decltype(spec)>::Type>::kName)
                      .c_str(),
                  w, r);
    }
    if (it != by_name.end()) by_name.erase(it);
  });
  for (const auto& [name, t] : by_name) {  // topics outside the catalogue
    std::printf("%-18s %-16s %7d %7d\n", name.c_str(), t.type_name.c_str(), t.writers, t.readers);
  }
  return 0;
}

template <class T>
int echo(const Options& o, ud::Participant& p, const ud::TopicSpec<T>& spec) {
  ud::Reader<T> r(p, spec, spec.reader_all_profile);
  long n = 0;
  T s;
  while (o.count == 0 || n < o.count) {
    const auto w = r.wait(1s);
    if (w == ud::WaitResult::kShutdown) break;
    while ((o.count == 0 || n < o.count) && r.take_next(s)) {
      std::cout << ud::format_sample(s) << "---\n";
      ++n;
    }
    std::cout.flush();
  }
  return 0;
}

// Interval statistics over a set of samples (running sums, no storage).
struct IntervalStats {
  long n = 0;
  double sum = 0, sum_sq = 0, min = 0, max = 0;
  void add(double d) {
    min = n == 0 ? d : std::min(min, d);
    max = n == 0 ? d : std::max(max, d);
    sum += d;
    sum_sq += d * d;
    ++n;
  }
  double mean() const { return n ? sum / static_cast<double>(n) : 0.0; }
  double sd() const {
    if (n == 0) return 0.0;
    const double m = mean();
    return std::sqrt(std::max(0.0, sum_sq / static_cast<double>(n) - m * m));
  }
};

// Rate statistics of one topic: a line per window, and a total over the whole run.
template <class T>
int hz(const Options& o, ud::Participant& p, const ud::TopicSpec<T>& spec) {
  ud::Reader<T> r(p, spec, spec.reader_all_profile);
  std::map<std::string, std::uint64_t> last_seq;  // per instance key
  std::uint64_t gaps = 0, total = 0;
  IntervalStats window, all;
  std::optional<std::chrono::steady_clock::time_point> first, last;
  auto window_start = std::chrono::steady_clock::now();
  long window_n = 0;
  auto print = [&](const char* what, double rate, const IntervalStats& st, long n) {
    std::printf("%s rate %.1f Hz  interval mean %.3f ms  min %.3f  max %.3f  jitter(sd) %.3f ms"
                "  samples %ld  seq gaps %llu\n",
                what, rate, st.mean() * 1e3, st.min * 1e3, st.max * 1e3, st.sd() * 1e3, n,
                static_cast<unsigned long long>(gaps));
    std::fflush(stdout);
  };
  T s;
  while (o.count == 0 || static_cast<long>(total) < o.count) {
    if (r.wait(100ms) == ud::WaitResult::kShutdown) break;
    while (r.take_next(s)) {
      const auto now = std::chrono::steady_clock::now();
      if (last) {
        const double d = std::chrono::duration<double>(now - *last).count();
        window.add(d);
        all.add(d);
      } else {
        first = now;
      }
      last = now;
      std::string key;
      std::uint64_t seq = 0;
      const auto& keys = uvms::msg::TypeTraits<T>::kKeys;
      ud::for_each_column(s, [&](const std::string& name, std::string_view v) {
        if (std::find(keys.begin(), keys.end(), name) != keys.end()) {
          key += std::string(v) + "/";
        }
        if (name == "seq") seq = std::strtoull(std::string(v).c_str(), nullptr, 10);
      });
      if (auto it = last_seq.find(key); it != last_seq.end() && seq > it->second + 1) {
        gaps += seq - it->second - 1;
      }
      last_seq[key] = seq;
      ++total;
      ++window_n;
      if (o.count != 0 && static_cast<long>(total) >= o.count) break;
    }
    const auto now = std::chrono::steady_clock::now();
    const double span = std::chrono::duration<double>(now - window_start).count();
    if (span >= o.window_s) {
      print("window", static_cast<double>(window_n) / span, window, window_n);
      window = IntervalStats{};
      window_n = 0;
      window_start = now;
    }
  }
  // The total rate: samples after the first over the time from the first to the last.
  const double span = first && last ? std::chrono::duration<double>(*last - *first).count() : 0;
  print("total ", span > 0 ? static_cast<double>(all.n) / span : 0.0, all,
        static_cast<long>(total));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ud::ShutdownSignals::block();
  CLI::App app{"uvms-topic: list, echo and measure live UVMS topics over DDS"};
  app.require_subcommand(1);
  Options o;
  auto add_common = [&](CLI::App* sub) {
    sub->add_option("--domain", o.domain, "DDS domain (default: $UVMS_DOMAIN, else 0)")
        ->check(CLI::Range(0, 232));
    sub->add_option("--profiles", o.profiles, "QoS profile XML (default: the installed one)");
    sub->add_option("--vendor", o.vendor,
                    "DDS implementation (default: $UVMS_DDS_VENDOR, else cyclonedds)")
        ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
    sub->add_option("--cyclone-config", o.cyclone_config,
                    "Cyclone DDS XML (default: cyclonedds.xml beside the profiles)");
    sub->add_option("--security-dir", o.security_dir,
                    "join a secured domain (dds.security: on) with the read-only identity "
                    "'topic' of this folder (uvms-compose security init)");
  };
  auto* list = app.add_subcommand("list", "topics seen on the domain, with writer/reader counts");
  add_common(list);
  list->add_option("--wait", o.discovery_s, "seconds of discovery before listing")
      ->capture_default_str();
  list->add_flag("--all", o.all, "also list catalogue topics nobody uses");
  auto* ech = app.add_subcommand("echo", "print samples of a topic, field by field");
  add_common(ech);
  ech->add_option("topic", o.topic, "topic name, e.g. uvms/state")->required();
  ech->add_option("--count", o.count, "exit after N samples (0: until Ctrl-C)");
  auto* rate = app.add_subcommand("hz", "rate, jitter and sequence gaps of a topic");
  add_common(rate);
  rate->add_option("topic", o.topic, "topic name, e.g. uvms/state")->required();
  rate->add_option("--count", o.count, "exit after N samples (0: until Ctrl-C)");
  rate->add_option("--window", o.window_s, "seconds per report")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    ud::Participant p(participant_options(o, list->parsed()));
    ud::ShutdownSignals signals([&](int) { p.shutdown(); });
    if (list->parsed()) return cmd_list(o, p);
    int rc = 0;
    const bool known = with_topic(o.topic, [&](const auto& spec) {
      rc = ech->parsed() ? echo(o, p, spec) : hz(o, p, spec);
    });
    if (!known) {
      std::fprintf(stderr, "uvms-topic: unknown topic '%s' (known: %s)\n", o.topic.c_str(),
                   known_topics().c_str());
      return 2;
    }
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-topic: %s\n", e.what());
    return 1;
  }
}
