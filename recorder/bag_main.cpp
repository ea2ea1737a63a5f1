// uvms-bag: info, export, diff, play and plot over recordings (run.db, recorder/bag.hpp).
// Errors are one line, "uvms-bag: FILE: reason"; exit 2 for bad input (not a recording,
// truncated, unknown topic, bad arguments), 1 for runtime failures; diff exits 1 on a
// difference.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "dds/participant.hpp"
#include "dds/profiles.hpp"
#include "dds/signals.hpp"
#include "recorder/bag_tools.hpp"

namespace ub = uvms::bag;
namespace ud = uvms::dds;

namespace {

struct Options {
  std::string bag, bag_b;
  std::vector<std::string> topics;
  bool json = false;
  std::string csv_dir, out_dir;
  double rate = 1.0, start_s = 0, wait_s = 3.0;
  bool loop = false;
  std::optional<int> domain;
  std::string profiles;
  std::string vendor;  // empty: ud::default_vendor()
  std::string cyclone_config;
  std::string security_dir;
};

// --domain, else $UVMS_DOMAIN, else 0 (as uvms-topic).
int resolve_domain(const std::optional<int>& cli) {
  if (cli) return *cli;
  if (const char* env = std::getenv("UVMS_DOMAIN"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long d = std::strtol(env, &end, 10);
    if (*end != '\0' || d < 0 || d > 232) {
      throw ub::InputError(std::string("UVMS_DOMAIN='") + env +
                           "': expected an integer in [0, 232]");
    }
    return static_cast<int>(d);
  }
  return 0;
}

void warn_skipped(const std::string& bag, const std::vector<std::string>& skipped) {
  for (const auto& t : skipped) {
    std::fprintf(stderr, "uvms-bag: %s: skipped topic %s (not in the topic catalogue)\n",
                 bag.c_str(), t.c_str());
  }
}

int run_info(const Options& o) {
  const ub::BagReader bag(o.bag);
  const auto s = ub::summarize(bag);
  std::cout << (o.json ? ub::info_json(s) : ub::info_text(s));
  return 0;
}

int run_export(const Options& o) {
  const ub::BagReader bag(o.bag);
  const auto r = ub::export_csv(bag, o.csv_dir, o.topics);
  for (const auto& t : r.topics) {
    std::cout << t.file.string() << ": " << t.rows << " rows (" << t.topic << ")\n";
  }
  warn_skipped(o.bag, r.skipped);
  return 0;
}

int run_diff(const Options& o) {
  const ub::BagReader a(o.bag);
  const ub::BagReader b(o.bag_b);
  const auto r = ub::diff(a, b, o.topics);
  std::cout << r.text();
  return r.identical() ? 0 : 1;
}

int run_play(const Options& o) {
  const ub::BagReader bag(o.bag);
  ub::PlayOptions po;
  po.rate = o.rate;
  po.topics = o.topics;
  po.start_s = o.start_s;
  po.loop = o.loop;
  po.wait_readers_s = o.wait_s;
  po.domain = resolve_domain(o.domain);
  po.profiles_file =
      o.profiles.empty() ? ud::default_profiles_file() : std::filesystem::path(o.profiles);
  po.vendor = o.vendor.empty() ? ud::default_vendor() : *ud::parse_vendor(o.vendor);
  po.cyclone_config_file = o.cyclone_config.empty() ? ud::default_cyclone_config_file()
                                                    : std::filesystem::path(o.cyclone_config);
  po.security_dir = o.security_dir;
  po.progress = &std::cout;
  ub::StopToken stop;
  ud::ShutdownSignals signals([&](int) { stop.request(); });
  const auto r = ub::play(bag, po, stop);
  warn_skipped(o.bag, r.skipped);
  std::cout << "uvms-bag: played " << r.samples << " samples in " << r.seconds << " s"
            << (r.loops > 1 ? " (" + std::to_string(r.loops) + " passes)" : "")
            << (r.stopped ? ", stopped by signal" : "") << '\n';
  if (r.failed > 0) {
    std::fprintf(stderr, "uvms-bag: %s: %llu writes failed\n", o.bag.c_str(),
                 static_cast<unsigned long long>(r.failed));
    return 1;
  }
  return 0;
}

int run_plot(const Options& o) {
  const ub::BagReader bag(o.bag);
  ub::plot(bag, o.out_dir);
  std::cout << "uvms-bag: plots in " << o.out_dir << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"uvms-bag: inspect, export, compare, replay and plot UVMS recordings (run.db)"};
  app.require_subcommand(1);
  Options o;
  auto add_topics = [&](CLI::App* sub, const char* what) {
    sub->add_option("--topics", o.topics, what)->delimiter(',');
  };

  auto* info = app.add_subcommand("info",
                                  "format, duration, and per topic: type, QoS, samples, "
                                  "writers with sequence gaps and duplicates");
  info->add_option("RUN.db", o.bag, "the recording")->required();
  info->add_flag("--json", o.json, "print the same as JSON");

  auto* exp = app.add_subcommand("export",
                                 "one CSV per topic: recv_ns,source_ns,writer_seq, "
                                 "then a column per field");
  exp->add_option("RUN.db", o.bag, "the recording")->required();
  exp->add_option("--csv", o.csv_dir, "output directory (created)")->required();
  add_topics(exp, "comma-separated topics (default: every recorded topic)");

  auto* dif = app.add_subcommand(
      "diff",
      "compare two recordings per topic: the payloads of each instance in recording order "
      "(writer GUIDs and timestamps ignored); prints the first differing sample or "
      "\"identical\"; exit 0 if every compared topic is identical, 1 otherwise; uvms/health "
      "is skipped unless named in --topics (wall-clock times and pids)");
  dif->add_option("A.db", o.bag, "recording A")->required();
  dif->add_option("B.db", o.bag_b, "recording B")->required();
  add_topics(dif,
             "comma-separated topics (default: every topic except uvms/health, whose samples "
             "carry wall-clock times and pids)");

  // CLI::NonNegativeNumber would print the largest double in its message.
  const CLI::Validator kNonNegative(
      [](std::string& v) -> std::string {
        double d = -1;
        return CLI::detail::lexical_cast(v, d) && d >= 0 ? "" : "'" + v + "' is not a number >= 0";
      },
      "");
  auto* ply = app.add_subcommand("play",
                                 "republish a recording on a DDS domain with the "
                                 "original timing; Ctrl-C stops");
  ply->add_option("RUN.db", o.bag, "the recording")->required();
  ply->add_option("--rate", o.rate,
                  "speed factor (receive-time deltas / R); 0: as fast as the readers "
                  "acknowledge")
      ->capture_default_str()
      ->check(kNonNegative);
  add_topics(ply, "comma-separated topics (default: every recorded topic)");
  ply->add_option("--start", o.start_s, "start S seconds after the first sample")
      ->check(kNonNegative);
  ply->add_flag("--loop", o.loop, "repeat until Ctrl-C");
  ply->add_option("--wait", o.wait_s, "seconds to wait for readers on every topic first")
      ->capture_default_str()
      ->check(kNonNegative);
  ply->add_option("--domain", o.domain, "DDS domain (default: $UVMS_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  ply->add_option("--profiles", o.profiles, "QoS profile XML (default: the installed one)");
  ply->add_option("--vendor", o.vendor,
                  "DDS implementation (default: $UVMS_DDS_VENDOR, else cyclonedds)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  ply->add_option("--cyclone-config", o.cyclone_config,
                  "Cyclone DDS XML (default: cyclonedds.xml beside the profiles)");
  ply->add_option("--security-dir", o.security_dir,
                  "play onto a secured domain with the identity 'replay' of this folder "
                  "(uvms-compose security init)");

  auto* plt = app.add_subcommand("plot",
                                 "export the CSVs into DIR/csv and render the plots "
                                 "(share/uvms/plots.py) into DIR");
  plt->add_option("RUN.db", o.bag, "the recording")->required();
  plt->add_option("--out", o.out_dir, "output directory")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::fprintf(stderr, "uvms-bag: %s\n", e.what());
    return 2;
  }

  try {
    if (info->parsed()) return run_info(o);
    if (exp->parsed()) return run_export(o);
    if (dif->parsed()) return run_diff(o);
    if (ply->parsed()) {
      ud::ShutdownSignals::block();  // before the participant starts any thread
      return run_play(o);
    }
    return run_plot(o);
  } catch (const ub::BagError& e) {
    std::fprintf(stderr, "uvms-bag: %s\n", e.what());
    return 2;
  } catch (const ub::InputError& e) {
    std::fprintf(stderr, "uvms-bag: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-bag: %s\n", e.what());
    return 1;
  }
}
