// The controller's gains validation over DDS: bad gains messages are rejected and counted,
// a good one is switched to at state_seq + gains.delay_steps.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "controller/gains.hpp"
#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "node/gains_message.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace ut = uvms::testing;
namespace ud = uvms::dds;

namespace {

// The message an optimiser would send for g (node::to_message), with these ids.
uvms::Gains message(uvms::control::GainSet g, std::uint64_t seq, std::uint32_t instance,
                    std::uint64_t state_seq) {
  g.seq = seq;
  g.instance = instance;
  g.state_seq = state_seq;
  g.feasible = true;
  uvms::Gains m;
  uvms::node::to_message(g, m);
  return m;
}

}  // namespace

TEST(Gains, BadMessagesAreRejectedAndCountedAGoodOneSwitchesAfterTheDelay) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("gains");
  // This test plays the optimiser of run "gains-test" (node/intake.hpp: a writer of another
  // run or role would be refused as foreign).
  auto po = ut::participant_options(lease.domain(), "gains-test");
  po.user_data = ud::to_user_data({"gains-test", "optimizer"});
  ud::Participant p(po);
  ud::Writer<uvms::Gains> w(p, ud::topics::kGains);
  ud::Reader<uvms::Command> commands(p, ud::topics::kCommand,
                                     ud::topics::kCommand.reader_all_profile);
  const auto good = uvms::control::default_gains(uvms::config::GainsSection{}, {});
  auto nan = good;
  nan.v(3) = std::nan("");
  auto zero_p = good;
  zero_p.p(0) = 0.0;
  auto not_spd = good;
  not_spd.x12(4) = 10.0 * std::sqrt(good.x11(4) * good.x22(4));
  auto faster = good;  // a valid, different set
  for (int i = 0; i < 12; ++i) faster.p(i) *= 1.5;

  ut::ChildProcess compose(
      {(ut::bin_dir() / "uvms-compose").string(), "up",
       (ut::source_dir() / "deploy/scenarios/grasp.yaml").string(), "--out",
       (dir / "run").string(), "--domain", std::to_string(lease.domain()), "--run-id",
       "gains-test", "--quiet", "--set",
       "duration_s=0.6", "--set", "gains.delay_steps=100", "--set", "optimizer.instances=0",
       "--set", "recorder.plots=false", "--set", "plant.extra_state_readers=1"},
      dir / "compose.log");
  // This reader of uvms/command and the gains writer are outside the graph, so nothing waits
  // for them: the test holds the run (plant.extra_state_readers = 1: the plant waits for our
  // uvms/state reader) until the reader has matched the controller's writer and the writer the
  // gains readers of the recorder, the observer and the controller, and only then writes the
  // gains (sent at once to matched readers; kept ones reach a late reader only at a
  // heartbeat, 100 ms, which lockstep outruns) and subscribes.
  std::optional<ud::Reader<uvms::State>> states;
  std::map<std::uint64_t, std::uint64_t> gains_seq_of;  // state_seq -> gains_seq in use
  std::optional<int> status;
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (!status && std::chrono::steady_clock::now() < deadline) {
    if (!states && commands.matched_writers() > 0 && w.matched_readers() >= 3) {
      // Separate instances (TRANSIENT_LOCAL, KEEP_LAST 1 per instance): each is kept.
      ASSERT_TRUE(w.write(message(nan, 1, 1, 0)));
      ASSERT_TRUE(w.write(message(zero_p, 2, 2, 0)));
      ASSERT_TRUE(w.write(message(not_spd, 3, 3, 0)));
      ASSERT_TRUE(w.write(message(faster, 4, 4, 200)));
      states.emplace(p, ud::topics::kState);
    }
    if (states) states->take_all([](const uvms::State&) {});
    commands.take_all([&](const uvms::Command& c) { gains_seq_of[c.state_seq()] = c.gains_seq(); });
    status = compose.wait(0ms);
    if (!status) commands.wait(50ms);
  }
  commands.take_all([&](const uvms::Command& c) { gains_seq_of[c.state_seq()] = c.gains_seq(); });
  ASSERT_TRUE(status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0)
      << ut::read_file(dir / "compose.log");
  const auto m = nlohmann::json::parse(ut::read_file(dir / "run/metrics/controller.json"));
  // The NaN set is refused at the node's edge (non-finite), the other two by the gains' own
  // checks (p > 0, X positive definite).
  EXPECT_EQ(m["rejected"]["uvms/gains"]["non_finite"], 1) << m["rejected"].dump();
  EXPECT_EQ(m["controller"]["gains_rejected"], 2);
  EXPECT_EQ(m["summary"]["gains_updates"], 1);
  ASSERT_EQ(gains_seq_of.size(), 600u);
  EXPECT_EQ(gains_seq_of.at(299), 0u);  // the defaults until state_seq 200 + 100
  EXPECT_EQ(gains_seq_of.at(300), 4u);
  EXPECT_EQ(gains_seq_of.at(599), 4u);
}
