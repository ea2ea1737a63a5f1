// The dds/ layer between separate processes on a private loopback domain, on each vendor and
// across the two (a Fast DDS participant and a Cyclone DDS one on the same domain).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <csignal>

#include <atomic>
#include <future>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/fields.hpp"
#include "dds/profiles.hpp"
#include "tests/support/fill.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace ut = uvms::testing;

namespace {

ud::Participant::Options options(int domain, ud::Vendor vendor = ud::Vendor::kFastdds) {
  return {.domain = domain,
          .vendor = vendor,
          .profiles_file = ut::profiles_file(),
          .cyclone_config_file = ut::cyclone_config_file(),
          .name = "dds_test"};
}

// (this process's vendor, the peer process's vendor)
using VendorPair = std::tuple<ud::Vendor, ud::Vendor>;
std::string pair_name(const ::testing::TestParamInfo<VendorPair>& i) {
  return std::string(ud::vendor_name(std::get<0>(i.param))) + "_with_" +
         std::string(ud::vendor_name(std::get<1>(i.param)));
}
std::string peer_env(ud::Vendor v) {
  return "UVMS_DDS_VENDOR=" + std::string(ud::vendor_name(v));
}
constexpr auto kFast = ud::Vendor::kFastdds;
constexpr auto kCyclone = ud::Vendor::kCyclonedds;
const auto kAllPairs = ::testing::Values(VendorPair{kFast, kFast}, VendorPair{kCyclone, kCyclone},
                                         VendorPair{kFast, kCyclone}, VendorPair{kCyclone, kFast});

class CrossVendor : public ::testing::TestWithParam<VendorPair> {};
class EachVendor : public ::testing::TestWithParam<ud::Vendor> {};
std::string vendor_param_name(const ::testing::TestParamInfo<ud::Vendor>& i) {
  return std::string(ud::vendor_name(i.param));
}

template <class T>
void expect_round_trip(ud::Participant& p, const ud::TopicSpec<T>& spec, std::uint64_t seed) {
  const std::string echo_name = "echo/" + std::string(spec.name);
  const ud::TopicSpec<T> echo{echo_name, spec.writer_profile, spec.reader_profile,
                              spec.reader_all_profile};
  ud::Writer<T> w(p, spec);
  ud::Reader<T> r(p, echo, spec.reader_all_profile);
  ASSERT_EQ(w.wait_for_readers(1, 20s), ud::WaitResult::kReady) << spec.name;
  ASSERT_EQ(r.wait_for_writers(1, 20s), ud::WaitResult::kReady) << spec.name;
  T sent;
  ut::fill_distinct(sent, seed);
  ASSERT_TRUE(w.write(sent));
  T got;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  bool received = false;
  while (!received && std::chrono::steady_clock::now() < deadline) {
    if (r.wait(1s) == ud::WaitResult::kReady) {
      received = r.take_next(got);
    } else {
      // Discovery is per side: the peer's echo writer may not have matched our reader when
      // it echoed (VOLATILE: that echo is gone). The same sample again is the same test.
      w.write(sent);
    }
  }
  ASSERT_TRUE(received) << spec.name << ": no echo within 20 s";
  EXPECT_TRUE(ut::differing_fields(sent, got).empty())
      << spec.name << ": fields differ, first: " << ut::differing_fields(sent, got).front();
  // The fill gives every field a value different from its default, so equality above is
  // not trivially met by two default-constructed samples.
  EXPECT_FALSE(ut::differing_fields(sent, T{}).empty());
}

}  // namespace

TEST_P(CrossVendor, EveryIdlTypeRoundTripsFieldByFieldThroughAnotherProcess) {
  const auto [local, remote] = GetParam();
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("roundtrip");
  ut::ChildProcess peer({(ut::bin_dir() / "dds_peer").string(), "echo",
                         std::to_string(lease.domain()), ut::profiles_file().string(), "30"},
                        dir / "peer.log", {peer_env(remote)});
  ud::Participant p(options(lease.domain(), local));
  std::uint64_t seed = 1;
  std::size_t types = 0;
  ud::for_each_topic([&](const auto& spec) {
    expect_round_trip(p, spec, seed++);
    ++types;
  });
  expect_round_trip(p, ud::topics::kReport, seed++);  // uvms-compose's, outside the catalogue
  ++types;
  EXPECT_EQ(types, std::tuple_size_v<uvms::msg::AllTypes>);
}

TEST_P(CrossVendor, ReliableStreamOf5000SamplesAt1kHzArrivesCompleteAndInOrder) {
  const auto [local, remote] = GetParam();
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("stream");
  ud::Participant p(options(lease.domain(), local));
  // The recorder's profile: the writer waits for one matched reader, but this reader may match
  // the writer later (across vendors, under load: the first sample was lost with
  // stream_reader_all); the writer's history fills that in.
  ud::Reader<uvms::State> r(p, ud::topics::kState, "stream_reader_history");
  constexpr std::uint64_t kCount = 5000;
  ut::ChildProcess peer({(ut::bin_dir() / "dds_peer").string(), "stream",
                         std::to_string(lease.domain()), ut::profiles_file().string(),
                         std::to_string(kCount), "1000"},
                        dir / "peer.log", {peer_env(remote)});
  std::uint64_t expected = 1, received = 0, out_of_order = 0;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (received < kCount && std::chrono::steady_clock::now() < deadline) {
    if (r.wait(500ms) != ud::WaitResult::kReady) continue;
    r.take_all([&](const uvms::State& s) {
      if (s.seq() != expected) ++out_of_order;
      expected = s.seq() + 1;
      ++received;
    });
  }
  EXPECT_EQ(received, kCount);
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(r.lost(), 0u);
  const auto status = peer.wait(30s);
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << ut::read_file(dir / "peer.log");
}

INSTANTIATE_TEST_SUITE_P(DdsLayer, CrossVendor, kAllPairs, pair_name);

TEST_P(EachVendor, AStalledReaderNeitherBlocksNorLosesAStreamWithinTheWritersHistory) {
  // A reader that stops answering for a while (a recorder or an optimiser descheduled on a
  // busy machine) must not hold up a 1 kHz loop's writer, nor cost it samples: a reliable
  // writer may block for max_blocking_time (100 ms in the profile) or refuse the sample once
  // its history or unacknowledged bytes run out. 900 samples are written at once with the
  // reader stopped (SIGSTOP), within the writer's history of 1000: every write is accepted,
  // and the reader gets every sample once it runs again.
  const ud::Vendor vendor = GetParam();
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("stalled_reader");
  ud::Participant p(options(lease.domain(), vendor));
  ud::Writer<uvms::State> w(p, ud::topics::kState);
  ut::ChildProcess peer({(ut::bin_dir() / "dds_peer").string(), "read",
                         std::to_string(lease.domain()), ut::profiles_file().string(), "3"},
                        dir / "peer.log", {peer_env(vendor)});
  ASSERT_EQ(w.wait_for_readers(1, 20s), ud::WaitResult::kReady);
  uvms::State s;
  s.seq(1);
  ASSERT_TRUE(w.write(s));
  ASSERT_TRUE(w.wait_for_acknowledgments(20s));
  peer.signal(SIGSTOP);
  constexpr std::uint64_t kStalled = 900;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint64_t i = 2; i <= kStalled + 1; ++i) {
    s.seq(i);
    w.write(s);
  }
  const double write_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  peer.signal(SIGCONT);
  std::printf("%llu writes to a stalled reader in %.1f ms\n",
              static_cast<unsigned long long>(kStalled), write_ms);
  EXPECT_EQ(w.failed(), 0u) << "of " << kStalled << " writes to a stalled reader were refused, in "
                            << write_ms << " ms";
  EXPECT_TRUE(w.wait_for_acknowledgments(20s));
  const auto status = peer.wait(30s);
  ASSERT_TRUE(status.has_value());
  const std::string log = ut::read_file(dir / "peer.log");
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << log;
  EXPECT_NE(log.find("dds_peer: read " + std::to_string(kStalled + 1) + "\n"), std::string::npos)
      << log;
}

TEST_P(EachVendor, ShutdownWakesAWaitingReader) {
  ut::DomainLease lease;
  ud::Participant p(options(lease.domain(), GetParam()));
  ud::Reader<uvms::Command> r(p, ud::topics::kCommand);
  auto waiter = std::async(std::launch::async, [&] { return r.wait(60s); });
  std::this_thread::sleep_for(100ms);
  const auto t0 = std::chrono::steady_clock::now();
  p.shutdown();
  ASSERT_EQ(waiter.wait_for(2s), std::future_status::ready);
  EXPECT_EQ(waiter.get(), ud::WaitResult::kShutdown);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  // Later waits return at once.
  EXPECT_EQ(r.wait(10s), ud::WaitResult::kShutdown);
}

TEST_P(EachVendor, WaitTimesOutOnTheWallClockWithoutData) {
  ut::DomainLease lease;
  ud::Participant p(options(lease.domain(), GetParam()));
  ud::Reader<uvms::Estimate> r(p, ud::topics::kEstimate);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(r.wait(80ms), ud::WaitResult::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 80ms);
  uvms::Estimate e;
  EXPECT_FALSE(r.take_latest(e));
}

TEST_P(EachVendor, TakeLatestKeepsOnlyTheNewestSample) {
  ut::DomainLease lease;
  ud::Participant p(options(lease.domain(), GetParam()));
  ud::Writer<uvms::Estimate> w(p, ud::topics::kEstimate);
  ud::Reader<uvms::Estimate> r(p, ud::topics::kEstimate);
  ASSERT_EQ(w.wait_for_readers(1, 20s), ud::WaitResult::kReady);
  uvms::Estimate e;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    e.seq(i);
    ASSERT_TRUE(w.write(e));
  }
  ASSERT_TRUE(w.wait_for_acknowledgments(10s));
  uvms::Estimate got;
  ASSERT_TRUE(r.take_latest(got));
  EXPECT_EQ(got.seq(), 5u);
  EXPECT_FALSE(r.take_latest(got));
}

TEST_P(EachVendor, CallbackReaderAnswersEverySampleFromTheReceiveThread) {
  ut::DomainLease lease;
  ud::Participant a(options(lease.domain(), GetParam()));
  auto ob = options(lease.domain(), GetParam());
  ob.name = "dds_test_b";
  ud::Participant b(ob);
  const ud::TopicSpec<uvms::State> ping{"test/ping", "stream_writer", "stream_reader",
                                        "stream_reader_all"};
  const ud::TopicSpec<uvms::State> pong{"test/pong", "stream_writer", "stream_reader",
                                        "stream_reader_all"};
  ud::Writer<uvms::State> answer(b, pong);
  std::atomic<int> calls{0};
  // (Within one process Fast DDS delivers intraprocess, on the writer's thread.)
  ud::Reader<uvms::State> echo(b, ping, [&](const uvms::State& s) {
    ++calls;
    answer.write(s);
  });
  ud::Writer<uvms::State> w(a, ping);
  ud::Reader<uvms::State> r(a, pong, pong.reader_all_profile);
  ASSERT_EQ(w.wait_for_readers(1, 20s), ud::WaitResult::kReady);
  ASSERT_EQ(r.wait_for_writers(1, 20s), ud::WaitResult::kReady);
  constexpr std::uint64_t kCount = 200;
  std::uint64_t expected = 1;
  for (std::uint64_t i = 1; i <= kCount; ++i) {
    uvms::State s;
    s.seq(i);
    ASSERT_TRUE(w.write(s));
    uvms::State got;
    bool ok = false;
    while (!ok && r.wait(5s) == ud::WaitResult::kReady) ok = r.take_next(got);
    ASSERT_TRUE(ok) << "no answer to " << i;
    EXPECT_EQ(got.seq(), expected++);
  }
  EXPECT_EQ(calls, static_cast<int>(kCount));
}

// A reader reuses its sample: a short string after a long one must not keep the long one's
// tail (the Cyclone backend's conversion once did, "plant" read as "plantder").
TEST_P(EachVendor, AShorterStringAfterALongerOneArrivesAsWritten) {
  ut::DomainLease lease;
  ud::Participant p(options(lease.domain(), GetParam()));
  ud::Writer<uvms::Health> w(p, ud::topics::kHealth);
  ud::Reader<uvms::Health> r(p, ud::topics::kHealth, ud::topics::kHealth.reader_all_profile);
  ASSERT_EQ(w.wait_for_readers(1, 20s), ud::WaitResult::kReady);
  const std::vector<std::string> names = {"recorder", "plant", "", "a-name-of-31-characters-exactly"};
  for (const auto& n : names) {
    uvms::Health h;
    h.node(n);
    h.text(n + n);
    ASSERT_TRUE(w.write(h));
  }
  ASSERT_TRUE(w.wait_for_acknowledgments(10s));
  // node is a key: instances may come in any order.
  std::vector<std::pair<std::string, std::string>> got, want;
  r.take_all([&](const uvms::Health& h) {
    got.emplace_back(h.node().to_string(), h.text().to_string());
  });
  for (const auto& n : names) want.emplace_back(n, n + n);
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  EXPECT_EQ(got, want);
}

INSTANTIATE_TEST_SUITE_P(DdsLayer, EachVendor, ::testing::Values(kFast, kCyclone),
                         vendor_param_name);

TEST(DdsLayer, BadConfigurationGivesOneLineErrors) {
  ut::DomainLease lease;
  auto o = options(lease.domain());
  o.profiles_file = "/nonexistent/profiles.xml";
  try {
    ud::Participant p(o);
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_STREQ(e.what(), "DDS profiles file '/nonexistent/profiles.xml' does not exist");
  }
  o = options(lease.domain());
  o.profile = "no_such_profile";
  try {
    ud::Participant p(o);
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_EQ(std::string(e.what()), "DDS participant profile 'no_such_profile' not found in '" +
                                         ut::profiles_file().string() + "'");
  }
  o = options(lease.domain(), ud::Vendor::kCyclonedds);
  o.cyclone_config_file = "/nonexistent/cyclonedds.xml";
  try {
    ud::Participant p(o);
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_STREQ(e.what(),
                 "Cyclone DDS configuration file '/nonexistent/cyclonedds.xml' does not exist");
  }
  o = options(lease.domain(), ud::Vendor::kCyclonedds);
  o.profiles_file = "/nonexistent/profiles.xml";
  try {
    ud::Participant p(o);
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_STREQ(e.what(), "DDS profiles file '/nonexistent/profiles.xml' does not exist");
  }
  o = options(lease.domain(), ud::Vendor::kCyclonedds);
  ud::Participant cyclone(o);
  try {
    ud::Writer<uvms::State> w(cyclone, ud::topics::kState, "no_such_writer_profile");
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_EQ(std::string(e.what()), "DDS data_writer profile 'no_such_writer_profile' not found in '" +
                                         ut::profiles_file().string() + "'");
  }
}

TEST(DdsFields, PrintsFieldNamesAndArraysOnOneLine) {
  uvms::State s;
  s.seq(42);
  s.q()[11] = 0.5;
  s.flags(3);
  const std::string text = ud::format_sample(s);
  EXPECT_NE(text.find("seq: 42\n"), std::string::npos) << text;
  EXPECT_NE(text.find("q: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("flags: 3\n"), std::string::npos);
  uvms::Command c;
  c.law(uvms::LAW_SMC);
  EXPECT_NE(ud::format_sample(c).find("law: LAW_SMC\n"), std::string::npos);
  uvms::Health h;
  h.node("plant");
  EXPECT_NE(ud::format_sample(h).find("node: \"plant\"\n"), std::string::npos);
}

TEST(DdsFields, ColumnsFlattenArraysInIdlOrder) {
  uvms::Estimate e;
  std::vector<std::string> names;
  ud::for_each_column(e, [&](std::string n, std::string_view) { names.push_back(n); });
  ASSERT_EQ(names.size(), 4u + 12u);
  EXPECT_EQ(names[0], "vehicle");
  EXPECT_EQ(names[4], "tau_c[0]");
  EXPECT_EQ(names[15], "tau_c[11]");
}

// The network part of each vendor's configuration is generated (dds/network.hpp): addresses
// go into the XML verbatim, so anything but dotted IPv4 is refused in one line; Cyclone
// refuses the Fast DDS discovery server.
TEST(DdsNetwork, GeneratedConfigurationHoldsOnlyIpv4AndRefusesServerOnCyclone) {
  ud::Network n;
  n.interfaces = {"10.231.0.1"};
  n.peers = {"10.231.0.1", "10.231.0.2"};
  n.participants = 40;
  const std::string fast = ud::fastdds_network_xml(n, "p");
  EXPECT_NE(fast.find("<address>10.231.0.1</address>"), std::string::npos);
  EXPECT_NE(fast.find("<maxInitialPeersRange>40</maxInitialPeersRange>"), std::string::npos);
  EXPECT_NE(fast.find("<udpv4><address>10.231.0.2</address></udpv4>"), std::string::npos);
  const std::string cyc = ud::cyclone_network_xml(n);
  EXPECT_NE(cyc.find("<NetworkInterface address=\"10.231.0.1\"/>"), std::string::npos);
  EXPECT_NE(cyc.find("<MaxAutoParticipantIndex>39</MaxAutoParticipantIndex>"), std::string::npos);
  EXPECT_NE(cyc.find("<Peer address=\"10.231.0.2\"/>"), std::string::npos);
  n.discovery = ud::Discovery::kServer;
  n.server_address = "10.231.0.1";
  EXPECT_NE(ud::fastdds_network_xml(n, "p").find("<discoveryProtocol>CLIENT</discoveryProtocol>"),
            std::string::npos);
  EXPECT_NE(ud::fastdds_server_xml(n).find("<prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>"),
            std::string::npos);
  EXPECT_THROW(ud::cyclone_network_xml(n), ud::DdsError);
  ud::Network bad;
  bad.interfaces = {"127.0.0.1\"/><Peer address=\"192.0.2.1"};
  try {
    (void)ud::cyclone_network_xml(bad);
    FAIL() << "no error";
  } catch (const ud::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("is not an IPv4 address"), std::string::npos) << e.what();
  }
  bad = {};
  bad.peers = {};
  EXPECT_THROW((void)ud::fastdds_network_xml(bad, "p"), ud::DdsError);
}
