#include "deploy/compose/study_runner.hpp"

#include <sys/utsname.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>

#include "config/metrics.hpp"
#include "config/study.hpp"
#include "dds/signals.hpp"
#include "deploy/compose/supervisor.hpp"

#ifndef UVMS_SOURCE_DIR
#define UVMS_SOURCE_DIR "."
#endif

namespace fs = std::filesystem;
namespace uc = uvms::config;
using Json = nlohmann::json;

namespace uvms::compose {

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown";
}

Json machine() {
  utsname u{};
  ::uname(&u);
  return {{"nproc", std::thread::hardware_concurrency()},
          {"cpu", cpu_model()},
          {"kernel", std::string(u.sysname) + " " + u.release},
          {"host", u.nodename}};
}

// The report script: installed beside the binaries' share folder, else the source tree.
fs::path report_script() {
  std::error_code ec;
  const auto exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share/uvms/study_report.py";
    if (fs::exists(installed)) return installed;
  }
  return fs::path(UVMS_SOURCE_DIR) / "deploy/study_report.py";
}

bool completed_run(const fs::path& dir) {
  try {
    const Json s = uc::read_json_file(dir / "summary.json");
    return s.value("outcome", "") == "completed";
  } catch (const std::exception&) {
    return false;
  }
}

std::vector<std::string> member_sets(const uc::Study& st, const uc::StudyMember& m,
                                     const std::vector<std::string>& cli, std::uint64_t seed) {
  std::vector<std::string> sets = st.set;
  sets.insert(sets.end(), m.set.begin(), m.set.end());
  sets.insert(sets.end(), cli.begin(), cli.end());
  sets.push_back("seed=" + std::to_string(seed));
  return sets;
}

// The command that reproduces this study, as the user would type it.
std::string command_line(const StudyOptions& o) {
  std::string c = "uvms-compose study " + o.file;
  if (!o.out.empty()) c += " --out " + o.out;
  if (o.seeds) c += " --seeds " + std::to_string(*o.seeds);
  if (!o.members.empty()) {
    c += " --members ";
    for (std::size_t i = 0; i < o.members.size(); ++i) c += (i ? "," : "") + o.members[i];
  }
  for (const auto& s : o.sets) c += " --set " + s;
  return c;
}

}  // namespace

int run_study(const StudyOptions& o, const RunScenario& run_scenario,
              const std::function<std::vector<std::string>(
                  const std::string&, const std::vector<std::string>&)>& validate_scenario) {
  const uc::Study st = uc::load_study(o.file);
  const std::string scenario = uc::study_scenario_path(st).string();
  const int seeds = o.seeds.value_or(st.seeds);
  if (seeds < 1 || seeds > 100) {
    std::fprintf(stderr, "uvms-compose study: --seeds %d is out of range [1, 100]\n", seeds);
    return 2;
  }
  std::vector<const uc::StudyMember*> members;
  for (const auto& want : o.members) {
    const uc::StudyMember* found = nullptr;
    for (const auto& m : st.members) found = m.name == want ? &m : found;
    if (!found) {
      std::string names;
      for (const auto& m : st.members) names += (names.empty() ? "" : ", ") + m.name;
      std::fprintf(stderr, "uvms-compose study: --members: '%s' is not a member of %s (%s)\n",
                   want.c_str(), st.name.c_str(), names.c_str());
      return 2;
    }
    members.push_back(found);
  }
  if (members.empty()) {
    for (const auto& m : st.members) members.push_back(&m);
  }

  // Everything is checked before the first run starts.
  std::vector<std::string> problems;
  if (st.kind == uc::StudyKind::kRuns) {
    for (const auto* m : members) {
      for (const auto& e :
           validate_scenario(scenario, member_sets(st, *m, o.sets, st.seed_start))) {
        problems.push_back("member " + m->name + ": " + e);
      }
    }
  } else {
    std::vector<std::string> sets = st.set;
    sets.insert(sets.end(), o.sets.begin(), o.sets.end());
    for (const auto& e : validate_scenario(scenario, sets)) problems.push_back(e);
  }
  for (const auto& p : problems)
    std::fprintf(stderr, "uvms-compose study: %s: %s\n", o.file.c_str(), p.c_str());
  if (!problems.empty()) return 2;

  const fs::path out =
      fs::absolute(o.out.empty() ? fs::path("runs") / (st.name + "-" + local_time("%Y%m%d-%H%M%S"))
                                 : fs::path(o.out));
  fs::create_directories(out / "logs");
  const auto t0 = std::chrono::steady_clock::now();
  Json j{{"study", st.name},           {"title", st.title},
         {"figures", st.figures},      {"kind", std::string(uc::enum_name(st.kind))},
         {"paper", st.paper},          {"source_file", st.source_file.string()},
         {"command", command_line(o)}, {"scenario_arg", st.scenario},
         {"scenario", scenario},       {"sets", st.set},
         {"cli_sets", o.sets},         {"detail_member", st.detail_member},
         {"machine", machine()},       {"started", local_time("%Y-%m-%d %H:%M:%S %Z")},
         {"members", Json::array()}};
  Json seed_list = Json::array();
  for (int k = 0; k < seeds; ++k)
    seed_list.push_back(st.seed_start + static_cast<std::uint64_t>(k));
  j["seeds"] = seed_list;
  for (const auto* m : members) {
    j["members"].push_back({{"name", m->name},
                            {"label", m->label.empty() ? m->name : m->label},
                            {"paper", m->paper},
                            {"sets", m->set},
                            {"runs", Json::array()}});
  }
  auto save = [&](const std::string& state) {
    j["state"] = state;
    j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    uc::write_json_atomically(out / "study.json", j);
  };
  save("running");

  int worst = 0;
  bool interrupted = false;
  if (st.kind == uc::StudyKind::kRuns) {
    const std::size_t total = members.size() * static_cast<std::size_t>(seeds);
    std::size_t n = 0;
    // Seed-major: an interrupted study still compares every member on the seeds it finished.
    for (int k = 0; k < seeds && !interrupted; ++k) {
      const std::uint64_t seed = st.seed_start + static_cast<std::uint64_t>(k);
      for (std::size_t i = 0; i < members.size() && !interrupted; ++i) {
        const auto& m = *members[i];
        const fs::path dir = out / m.name / ("seed-" + std::to_string(seed));
        ++n;
        int rc = 0;
        if (o.resume && completed_run(dir)) {
          std::printf("uvms-compose study %s: [%zu/%zu] %s seed %llu: kept (completed before)\n",
                      st.name.c_str(), n, total, m.name.c_str(),
                      static_cast<unsigned long long>(seed));
        } else {
          std::printf("uvms-compose study %s: [%zu/%zu] %s seed %llu -> %s\n", st.name.c_str(), n,
                      total, m.name.c_str(), static_cast<unsigned long long>(seed), dir.c_str());
          std::fflush(stdout);
          std::error_code ec;
          fs::remove_all(dir, ec);
          rc = run_scenario(scenario, member_sets(st, m, o.sets, seed), dir.string(), o.domain,
                            o.quiet);
          fs::remove_all(dir / "plots" / "csv", ec);  // run.db holds it all; uvms-bag export
        }
        j["members"][i]["runs"].push_back({{"seed", seed}, {"dir", dir.string()}, {"rc", rc}});
        if (rc == 130 || rc == 143) {
          interrupted = true;
          worst = rc;
        } else if (rc != 0) {
          worst = worst == 0 ? 1 : worst;
        }
        save(interrupted ? "interrupted" : "running");
      }
    }
  } else {
    const fs::path dir = out / "compare";
    std::vector<std::string> argv = {"uvms-optimizer", "compare", "--scenario",
                                     scenario,         "--out",   dir.string()};
    if (const auto exe = find_executable("uvms-optimizer")) argv[0] = exe->string();
    std::string algos;
    for (const auto* m : members) algos += (algos.empty() ? "" : ",") + m->name;
    argv.insert(argv.end(), {"--algorithms", algos});
    std::vector<std::string> sets = st.set;
    sets.insert(sets.end(), o.sets.begin(), o.sets.end());
    sets.push_back("optimizer.compare.repeats=" + std::to_string(seeds));
    sets.push_back("seed=" + std::to_string(st.seed_start));
    for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
    std::printf("uvms-compose study %s: uvms-optimizer compare (%s; %d repeats) -> %s\n",
                st.name.c_str(), algos.c_str(), seeds, dir.c_str());
    std::fflush(stdout);
    int rc = 0;
    if (o.resume && fs::exists(dir / "compare.json")) {
      std::printf("uvms-compose study %s: kept %s (completed before)\n", st.name.c_str(),
                  (dir / "compare.json").c_str());
    } else {
      dds::ShutdownSignals signals(nullptr);
      rc = run_tool(argv, {}, [&] { return signals.requested(); });
      interrupted = signals.requested();
    }
    j["compare"] = {{"dir", dir.string()}, {"rc", rc}, {"argv", argv}};
    worst = interrupted ? 130 : rc != 0 ? 1 : 0;
    for (std::size_t i = 0; i < members.size(); ++i) {
      j["members"][i]["runs"].push_back(
          {{"seed", st.seed_start}, {"dir", dir.string()}, {"rc", rc}});
    }
  }
  j["finished"] = local_time("%Y-%m-%d %H:%M:%S %Z");
  save(interrupted ? "interrupted" : "done");

  // The report covers whatever completed (also after Ctrl-C).
  std::printf("uvms-compose study %s: writing %s and the figures\n", st.name.c_str(),
              (out / "results.md").c_str());
  std::fflush(stdout);
  int report_rc = 0;
  {
    dds::ShutdownSignals signals(nullptr);
    report_rc =
        run_tool({"/usr/bin/python3", report_script().string(), (out / "study.json").string()}, {},
                 [&] { return signals.requested(); });
  }
  if (report_rc != 0) {
    std::fprintf(stderr, "uvms-compose study: the report failed (exit %d); the runs are in %s\n",
                 report_rc, out.c_str());
    return worst != 0 ? worst : 1;
  }
  std::printf("uvms-compose study %s: %s; results %s, figures %s\n", st.name.c_str(),
              interrupted  ? "interrupted"
              : worst == 0 ? "done"
                           : "done with failed runs",
              (out / "results.md").c_str(), (out / "figures").c_str());
  return worst;
}

}  // namespace uvms::compose
