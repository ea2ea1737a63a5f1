// uvms-test-node: a stand-in node for integration tests of uvms-compose and uvms-topic.
// It runs the real node shell (scenario, health, signals, metrics) and misbehaves on request.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include "dds/endpoint.hpp"
#include "node/node.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace un = uvms::node;

namespace {
struct TestOptions {
  double publish_state_hz = 0;
  double exit_after_s = 0;
  int exit_code = 0;
  double crash_after_s = 0;
  std::string crash_once_file;
  bool ignore_stop = false;
  double ready_delay_s = 0;
  bool hang_after_results = false;
};
}  // namespace

int main(int argc, char** argv) {
  TestOptions t;
  return un::run_node(
      argc, argv,
      {.name = "test-node",
       .about = "uvms-test-node: a stand-in node for tests",
       .add_options =
           [&](CLI::App& app) {
             app.add_option("--publish-state", t.publish_state_hz, "publish uvms/state at HZ");
             app.add_option("--exit-after", t.exit_after_s, "exit after S seconds (wall)");
             app.add_option("--exit-code", t.exit_code, "exit code when --exit-after ends it");
             app.add_option("--crash-after", t.crash_after_s, "abort after S seconds");
             app.add_option("--crash-once", t.crash_once_file,
                            "crash only if FILE does not exist yet (then create it)");
             app.add_flag("--ignore-stop", t.ignore_stop, "ignore SIGINT/SIGTERM");
             app.add_option("--ready-delay", t.ready_delay_s, "stay STARTING for S seconds");
             app.add_flag("--hang-after-results", t.hang_after_results,
                          "after results_ready, block for ever (a teardown that never ends)");
           }},
      [&](un::NodeRuntime& rt) {
        const auto t0 = std::chrono::steady_clock::now();
        auto elapsed = [&] {
          return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };
        bool crash = t.crash_after_s > 0;
        if (crash && !t.crash_once_file.empty()) {
          crash = !std::filesystem::exists(t.crash_once_file);
          if (crash) std::ofstream(t.crash_once_file) << "crashed\n";
        }
        ud::Writer<uvms::State> state(rt.participant(), ud::topics::kState);
        uvms::State s;
        s.vehicle(rt.scenario().vehicle);
        std::uint64_t seq = 0;
        const auto period = t.publish_state_hz > 0
                                ? std::chrono::duration<double>(1.0 / t.publish_state_hz)
                                : std::chrono::duration<double>(0.05);
        auto next = std::chrono::steady_clock::now();
        bool running = false;
        while (t.ignore_stop || !rt.stop_requested()) {
          if (!running && elapsed() >= t.ready_delay_s) {
            rt.health().set_state(uvms::NODE_RUNNING);
            running = true;
          }
          if (crash && elapsed() >= t.crash_after_s) std::abort();
          if (t.exit_after_s > 0 && elapsed() >= t.exit_after_s) break;
          if (t.publish_state_hz > 0 && running) {
            s.seq(++seq);
            s.t_ns(static_cast<std::int64_t>(seq) * 1000000);
            s.q()[0] = static_cast<double>(seq);
            state.write(s);
            rt.health().set_progress(s.t_ns(), seq);
          }
          next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
          std::this_thread::sleep_until(next);
        }
        rt.metrics()["summary"]["test_samples_published"] = seq;
        const int rc = rt.stop_requested() ? 0 : t.exit_code;
        if (t.hang_after_results) {
          rt.results_ready(rc);
          for (;;) std::this_thread::sleep_for(1s);  // as a Fast DDS writer deletion that spins
        }
        return rc;
      });
}
