// Reading scenario files: good input and every strict-reader error, with exact messages.

#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "config/loader.hpp"
#include "test_util.hpp"

namespace uvms::config {
namespace {

using testing::error_of;
using testing::TempFile;

constexpr const char* kGood = R"(name: pool_test
clock: realtime
seed: 18446744073709551615
vehicle: 7
duration_s: 12.5
dds:
  vendor: cyclonedds
  domain: 42
  profiles_file: qos/cyclone.xml
  participant_profile: p1
  liveness_timeout_s: 0.5
  discovery_timeout_s: 20
processes:
  - name: plant
    command: uvms-plant
    args: [--rate, "100", x y]
    cpus: [2, 3]
    required: false
    wait_ready: false
    ready_timeout_s: 5
    restart: on-failure
    max_restarts: 10
    ends_run: true
    stop_grace_s: 1.5
  - name: controller_1
    command: /usr/bin/uvms-controller
)";

std::string parse_error(const std::string& yaml) {
  return error_of([&] { parse_scenario(yaml, "test.yaml"); });
}

TEST(Loader, GoodFileReadsEveryValue) {
  const TempFile file(kGood);
  const Scenario s = load_scenario(file.path());
  EXPECT_EQ(s.name, "pool_test");
  EXPECT_EQ(s.clock, Clock::kRealtime);
  EXPECT_EQ(s.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(s.vehicle, 7u);
  EXPECT_EQ(s.duration_s, 12.5);
  EXPECT_EQ(s.dds.vendor, DdsVendor::kCyclonedds);
  EXPECT_EQ(s.dds.domain, 42);
  EXPECT_EQ(s.dds.profiles_file, "qos/cyclone.xml");
  EXPECT_EQ(s.dds.participant_profile, "p1");
  EXPECT_EQ(s.dds.liveness_timeout_s, 0.5);
  EXPECT_EQ(s.dds.discovery_timeout_s, 20.0);
  ASSERT_EQ(s.processes.size(), 2u);

  const ProcessConfig& plant = s.processes[0];
  EXPECT_EQ(plant.name, "plant");
  EXPECT_EQ(plant.command, "uvms-plant");
  EXPECT_EQ(plant.args, (std::vector<std::string>{"--rate", "100", "x y"}));
  EXPECT_EQ(plant.cpus, (std::vector<int>{2, 3}));
  EXPECT_FALSE(plant.required);
  EXPECT_FALSE(plant.wait_ready);
  EXPECT_EQ(plant.ready_timeout_s, 5.0);
  EXPECT_EQ(plant.restart, RestartPolicy::kOnFailure);
  EXPECT_EQ(plant.max_restarts, 10);
  EXPECT_TRUE(plant.ends_run);
  EXPECT_EQ(plant.stop_grace_s, 1.5);

  // Omitted keys keep their defaults.
  const ProcessConfig& controller = s.processes[1];
  EXPECT_EQ(controller.name, "controller_1");
  EXPECT_EQ(controller.command, "/usr/bin/uvms-controller");
  EXPECT_TRUE(controller.args.empty());
  EXPECT_TRUE(controller.cpus.empty());
  EXPECT_TRUE(controller.required);
  EXPECT_TRUE(controller.wait_ready);
  EXPECT_EQ(controller.ready_timeout_s, 15.0);
  EXPECT_EQ(controller.restart, RestartPolicy::kNever);
  EXPECT_EQ(controller.max_restarts, 3);
  EXPECT_FALSE(controller.ends_run);
  EXPECT_EQ(controller.stop_grace_s, 3.0);

  EXPECT_TRUE(s.source_file.is_absolute());
  EXPECT_EQ(s.source_file, std::filesystem::absolute(file.path()).lexically_normal());
}

TEST(Loader, EmptyDocumentGivesDefaults) {
  const Scenario s = parse_scenario("# nothing here\n", "test.yaml");
  EXPECT_EQ(s, Scenario{});
  EXPECT_EQ(s.dds.profiles_file, "qos/fastdds_profiles.xml");
  EXPECT_EQ(s.dds.liveness_timeout_s, 2.0);
}

TEST(Loader, FileErrorsNameTheFile) {
  const TempFile file("dds:\n  domain: abc\n");
  EXPECT_EQ(error_of([&] { load_scenario(file.path()); }),
            file.name() + ":2: dds.domain: expected an integer, got 'abc'");
  EXPECT_EQ(error_of([] { load_scenario("/nonexistent/uvms/x.yaml"); }),
            "/nonexistent/uvms/x.yaml: cannot open scenario file");
}

TEST(Loader, UnknownKey) {
  EXPECT_EQ(parse_error("dds:\n  domian: 3\n"),
            "test.yaml:2: dds.domian: unknown key (did you mean 'domain'?)");
  EXPECT_EQ(parse_error("seed: 1\ndds:\n  colour: red\n"), "test.yaml:3: dds.colour: unknown key");
  EXPECT_EQ(parse_error("nmae: x\n"), "test.yaml:1: nmae: unknown key (did you mean 'name'?)");
  EXPECT_EQ(parse_error("processes:\n  - name: a\n    command: b\n    cpu: [1]\n"),
            "test.yaml:4: processes[0].cpu: unknown key (did you mean 'cpus'?)");
}

// Found by fuzzing (tests/fuzz/corpus/scenario/stray_comma.yaml): yaml-cpp 0.7 returns empty
// documents for ever after a ',' in block context; LoadAll ran out of memory.
TEST(Loader, AStrayCommaIsAnErrorNotAHang) {
  EXPECT_EQ(parse_error("seed: 1\n,\n"), "test.yaml:2: malformed YAML: end of map not found");
  EXPECT_EQ(parse_error("- a\n,\n"), "test.yaml:2: expected a single YAML document, found another");
}

// Found by fuzzing (tests/fuzz/corpus/scenario/alias_bomb.yaml): six lines of nested aliases
// took 4 GB and minutes to walk. Aliases are refused before the document is built.
TEST(Loader, AliasesAreRefusedAtTheirLine) {
  EXPECT_EQ(parse_error("a: &a 3\nseed: *a\n"),
            "test.yaml:2: YAML aliases (*name) are not supported; write the value out");
  std::string bomb = "a: &a [1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (char c = 'b'; c <= 'j'; ++c) {
    bomb += std::string(1, c) + ": &" + c + " [";
    for (int i = 0; i < 8; ++i) bomb += std::string(i ? ", *" : "*") + static_cast<char>(c - 1);
    bomb += "]\n";
  }
  EXPECT_EQ(parse_error(bomb), "test.yaml:2: YAML aliases (*name) are not supported; write the value out");
}

TEST(Loader, UnknownKeyIsReportedBeforeTheMissingKeyItCauses) {
  EXPECT_EQ(parse_error("processes:\n  - nmae: a\n    command: b\n"),
            "test.yaml:2: processes[0].nmae: unknown key (did you mean 'name'?)");
}

TEST(Loader, DuplicateKey) {
  EXPECT_EQ(parse_error("seed: 1\nseed: 2\n"), "test.yaml:2: seed: duplicate key");
}

TEST(Loader, WrongType) {
  EXPECT_EQ(parse_error("dds:\n  domain: abc\n"),
            "test.yaml:2: dds.domain: expected an integer, got 'abc'");
  EXPECT_EQ(parse_error("duration_s: {a: 1}\n"),
            "test.yaml:1: duration_s: expected a number, got a map");
  EXPECT_EQ(parse_error("duration_s:\n  - 1\n"),
            "test.yaml:2: duration_s: expected a number, got a list");
  EXPECT_EQ(parse_error("clock: fast\n"),
            "test.yaml:1: clock: expected one of lockstep, realtime, got 'fast'");
  EXPECT_EQ(parse_error("dds:\n  vendor: rti\n"),
            "test.yaml:2: dds.vendor: expected one of fastdds, cyclonedds, got 'rti'");
  EXPECT_EQ(parse_error("processes:\n  - name: a\n    command: b\n    required: yes\n"),
            "test.yaml:4: processes[0].required: expected true or false, got 'yes'");
  EXPECT_EQ(parse_error("dds: 3\n"), "test.yaml:1: dds: expected a map, got '3'");
  EXPECT_EQ(parse_error("processes: plant\n"),
            "test.yaml:1: processes: expected a list of maps, got 'plant'");
  EXPECT_EQ(parse_error("processes:\n  - plant\n"),
            "test.yaml:2: processes[0]: expected a map, got 'plant'");
  EXPECT_EQ(parse_error("processes:\n  - name: a\n    command: b\n    args: -v\n"),
            "test.yaml:4: processes[0].args: expected a list of strings, got '-v'");
  EXPECT_EQ(parse_error("processes:\n  - name: a\n    command: b\n    cpus: [1, x]\n"),
            "test.yaml:4: processes[0].cpus[1]: expected an integer, got 'x'");
  EXPECT_EQ(parse_error("name: [a]\n"), "test.yaml:1: name: expected a string, got a list");
  EXPECT_EQ(parse_error("dds:\n  domain:\n"),
            "test.yaml:2: dds.domain: expected an integer, got nothing");
}

TEST(Loader, IntegerMustBeIntegralAndFitTheType) {
  EXPECT_EQ(parse_error("dds:\n  domain: 2.5\n"),
            "test.yaml:2: dds.domain: expected an integer, got '2.5'");
  EXPECT_EQ(parse_error("dds:\n  domain: 0x10\n"),
            "test.yaml:2: dds.domain: expected an integer, got '0x10'");
  EXPECT_EQ(parse_error("seed: -1\n"),
            "test.yaml:1: seed: expected a non-negative integer, got '-1'");
  EXPECT_EQ(parse_error("vehicle: 5000000000\n"),
            "test.yaml:1: vehicle: expected a non-negative integer, got '5000000000' (does not fit "
            "in uint32)");
  EXPECT_EQ(
      parse_error("dds:\n  domain: 99999999999\n"),
      "test.yaml:2: dds.domain: expected an integer, got '99999999999' (does not fit in int)");
  EXPECT_EQ(parse_scenario("dds:\n  domain: +5\n", "test.yaml").dds.domain, 5);
}

TEST(Loader, MissingRequiredKey) {
  EXPECT_EQ(parse_error("processes:\n  - name: plant\n"),
            "test.yaml:2: processes[0].command: missing required key");
  EXPECT_EQ(parse_error("seed: 2\nprocesses:\n  - name: a\n    command: b\n  - command: c\n"),
            "test.yaml:5: processes[1].name: missing required key");
}

TEST(Loader, OutOfRange) {
  EXPECT_EQ(parse_error("dds:\n  domain: 300\n"),
            "test.yaml:2: dds.domain: 300 is out of range [0, 232]");
  EXPECT_EQ(parse_error("dds:\n  domain: -1\n"),
            "test.yaml:2: dds.domain: -1 is out of range [0, 232]");
  EXPECT_EQ(parse_error("duration_s: 0\n"),
            "test.yaml:1: duration_s: 0 is out of range (0, 1e+06]");
  EXPECT_EQ(parse_error("dds:\n  liveness_timeout_s: 0.05\n"),
            "test.yaml:2: dds.liveness_timeout_s: 0.05 is out of range (0.05, 600]");
  EXPECT_EQ(parse_error("processes:\n  - name: a\n    command: b\n    cpus: [1, -2]\n"),
            "test.yaml:4: processes[0].cpus[1]: -2 is out of range [0, inf)");
  EXPECT_EQ(parse_error("vehicle: 1001\n"), "test.yaml:1: vehicle: 1001 is out of range [0, 1000]");
}

TEST(Loader, NonFiniteNumbers) {
  EXPECT_EQ(parse_error("duration_s: .nan\n"),
            "test.yaml:1: duration_s: expected a finite number, got '.nan'");
  EXPECT_EQ(parse_error("dds:\n  liveness_timeout_s: .inf\n"),
            "test.yaml:2: dds.liveness_timeout_s: expected a finite number, got '.inf'");
  EXPECT_EQ(parse_error("duration_s: 1e999\n"),
            "test.yaml:1: duration_s: expected a finite number, got '1e999'");
}

TEST(Loader, MalformedYaml) {
  EXPECT_EQ(parse_error("dds: [1,\nname: x\n"),
            "test.yaml:3: malformed YAML: end of sequence flow not found");
  EXPECT_EQ(parse_error("name: a\n  seed: 1\n"), "test.yaml:2: malformed YAML: illegal map value");
}

TEST(Loader, TopLevelMustBeOneMap) {
  EXPECT_EQ(parse_error("- a\n- b\n"), "test.yaml:1: expected a map at the top level");
  EXPECT_EQ(parse_error("\n\nhello\n"), "test.yaml:1: expected a map at the top level");
  EXPECT_EQ(parse_error("seed: 1\n---\nseed: 2\n"),
            "test.yaml:2: expected a single YAML document, found another");  // the ---
}

TEST(Loader, DuplicateProcessNames) {
  const std::string yaml =
      "processes:\n"
      "  - {name: plant, command: a}\n"
      "  - {name: controller, command: b}\n"
      "  - {name: observer, command: c}\n"
      "  - name: plant\n"
      "    command: d\n";
  EXPECT_EQ(parse_error(yaml), "test.yaml:5: processes[3].name: duplicate process name 'plant'");
}

// Cross-field checks that used to pass `uvms-compose validate` and fail at node start, or not
// at all (issue 14): the control rate against the plant step, the default gains against their
// bounds, the lockstep gains delay.
TEST(Loader, CrossFieldChecksNameTheKeyAndTheFix) {
  EXPECT_EQ(parse_error("controller:\n  rate_hz: 500\n"),
            "test.yaml:2: controller.rate_hz: 500 Hz does not match plant.dt_s = 0.001 s (1000 "
            "Hz): the controller answers every state; set rate_hz to 1 / dt_s");
  EXPECT_NO_THROW(parse_scenario("controller:\n  rate_hz: 500\nplant:\n  dt_s: 0.002\n", "t.yaml"));
  EXPECT_EQ(parse_error("gains:\n  p_max: 200\n"),
            "test.yaml:2: gains.p: gains.p[0] = 225 is outside [gains.p_min, gains.p_max] = [0.1, "
            "200]: the controller would reject its own defaults");
  EXPECT_EQ(parse_error("gains:\n  lambda: [20, 20, 20, 20, 20, 20, 20, 20, 20, 20, 20, 120]\n"),
            "test.yaml:2: gains.lambda: gains.lambda[11] = 120 is outside [gains.lambda_min, "
            "gains.lambda_max] = [1, 100]: the controller would reject its own defaults");
  EXPECT_EQ(parse_error("gains:\n  v_min: 50\n  v_max: 40\n"),
            "test.yaml:3: gains.v_max: gains.v_min = 50 must be below gains.v_max = 40");
  EXPECT_EQ(parse_error("optimizer:\n  instances: 1\ngains:\n  delay_steps: 0\n"),
            "test.yaml:4: gains.delay_steps: must be >= 1 with optimizer.instances > 0 in lockstep "
            "(got 0): the gains solved on state n P can switch in at n P + 1 at the earliest");
  EXPECT_NO_THROW(parse_scenario("gains:\n  delay_steps: 0\n", "t.yaml"));  // no optimiser
  EXPECT_NO_THROW(
      parse_scenario("clock: realtime\noptimizer:\n  instances: 1\ngains:\n  delay_steps: 0\n",
                     "t.yaml"));
}

TEST(Loader, HinfWeightsNeedTheCustomPresetAndResolvePerGroup) {
  EXPECT_EQ(parse_error("hinf:\n  vehicle: {c_e: 5}\n"),
            "test.yaml:2: hinf.vehicle: weights are given but hinf.weights is 'default': set "
            "hinf.weights: custom to use them");
  EXPECT_EQ(parse_error("hinf:\n  weights: unit\n  arm: {rho: 2}\n"),
            "test.yaml:3: hinf.arm: weights are given but hinf.weights is 'unit': set "
            "hinf.weights: custom to use them");
  EXPECT_EQ(parse_error("hinf:\n  weights: custom\n  arm: {rho: 0}\n"),
            "test.yaml:3: hinf.arm.rho: 0 is out of range (0, 1e+06]");
  const Scenario s = parse_scenario(
      "hinf:\n  weights: custom\n  vehicle: {c_e: 5, c_de: 0.5, rho: 2}\n", "test.yaml");
  EXPECT_EQ(resolved_weights(s.hinf, 0), (HinfGroupWeights{.c_e = 5, .c_de = 0.5, .rho = 2}));
  EXPECT_EQ(resolved_weights(s.hinf, 1), HinfGroupWeights{});
  HinfSection unit;
  unit.weights = HinfPreset::kUnit;
  EXPECT_EQ(resolved_weights(unit, 0), (HinfGroupWeights{.c_e = 1, .c_de = 1, .rho = 1}));
  EXPECT_EQ(parse_error("hinf:\n  weights: custom\n  arm: {rho: 0.05}\n"),
            "test.yaml:3: hinf.arm.rho: rho = 0.05 gives W = -1/rho^2 = -400.000000 outside "
            "gains.w_max "
            "= 100: raise gains.w_max or rho");
  EXPECT_EQ(parse_error("optimizer:\n  parametrization: cholesky\n").substr(0, 40),
            std::string("test.yaml:2: optimizer.parametrization: ").substr(0, 40));
}

TEST(Loader, ProcessNameIsValidated) {
  const std::string reason =
      " is not a valid process name (use 1-31 characters from a-z, 0-9, _ and -)";
  EXPECT_EQ(parse_error("processes:\n  - command: a\n    name: Plant\n"),
            "test.yaml:3: processes[0].name: 'Plant'" + reason);
  EXPECT_EQ(parse_error("processes:\n  - {name: '', command: a}\n"),
            "test.yaml:2: processes[0].name: ''" + reason);
  const std::string long_name(32, 'a');
  EXPECT_EQ(parse_error("processes:\n  - {name: " + long_name + ", command: a}\n"),
            "test.yaml:2: processes[0].name: '" + long_name + "'" + reason);
  EXPECT_EQ(parse_scenario("processes:\n  - {name: " + long_name.substr(1) + ", command: a}\n", "t")
                .processes[0]
                .name.size(),
            31u);
}

class DataPathTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("uvms_config_data_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(root_ / "deploy" / "scenarios");
    std::filesystem::create_directories(root_ / "deploy" / "qos");
    std::ofstream(root_ / "deploy" / "scenarios" / "x.yaml") << "name: x\n";
    std::ofstream(root_ / "deploy" / "qos" / "profiles.xml") << "<dds/>\n";
    std::ofstream(root_ / "deploy" / "scenarios" / "local.xml") << "<dds/>\n";
  }
  void TearDown() override { std::filesystem::remove_all(root_); }

  std::filesystem::path root_;
};

TEST_F(DataPathTest, ResolvesAgainstScenarioFolderThenParent) {
  const Scenario s = load_scenario(root_ / "deploy" / "scenarios" / "x.yaml");
  EXPECT_EQ(resolve_data_path(s, "local.xml"), root_ / "deploy" / "scenarios" / "local.xml");
  EXPECT_EQ(resolve_data_path(s, "qos/profiles.xml"), root_ / "deploy" / "qos" / "profiles.xml");
  EXPECT_EQ(resolve_data_path(s, (root_ / "deploy/qos/profiles.xml").string()),
            root_ / "deploy/qos/profiles.xml");
  EXPECT_EQ(error_of([&] { resolve_data_path(s, "qos/missing.xml"); }),
            "cannot find 'qos/missing.xml' (looked in " +
                (root_ / "deploy" / "scenarios").string() + ", " + (root_ / "deploy").string() +
                ", " + root_.string() + ", " + installed_data_dir().string() + ")");
}

// sched: auto resolves by role (DESIGN.md section 10.3); priority and nice only where they
// apply; the realtime loops' phases and waits fit in the period.
TEST(Loader, SchedulingResolvesByRoleAndRejectsSettingsThatDoNotApply) {
  const Scenario s = parse_scenario(
      "processes:\n"
      "  - {name: recorder, command: uvms-recorder}\n"
      "  - {name: plant, command: /opt/bin/uvms-plant}\n"
      "  - {name: controller, command: uvms-controller, priority: 80}\n"
      "  - {name: optimizer, command: uvms-optimizer}\n"
      "  - {name: tool, command: my-tool, sched: batch, nice: 5}\n",
      "t.yaml");
  EXPECT_EQ(resolve_sched(s.processes[0]).policy, SchedPolicy::kOther);
  const ResolvedSched plant = resolve_sched(s.processes[1]);
  EXPECT_EQ(plant.policy, SchedPolicy::kFifo);
  EXPECT_EQ(plant.priority, kDefaultRealtimePriority);
  EXPECT_EQ(resolve_sched(s.processes[2]).priority, 80);
  EXPECT_EQ(resolve_sched(s.processes[3]).policy, SchedPolicy::kIdle);
  const ResolvedSched tool = resolve_sched(s.processes[4]);
  EXPECT_EQ(tool.policy, SchedPolicy::kBatch);
  EXPECT_EQ(tool.nice, 5);
  EXPECT_EQ(tool.priority, 0);
  EXPECT_EQ(parse_error("processes:\n  - name: rec\n    command: uvms-recorder\n    priority: 10\n"),
            "test.yaml:4: processes[0].priority: applies to sched fifo and rr only; this process "
            "runs on 'other'");
  EXPECT_EQ(parse_error("processes:\n  - name: p\n    command: uvms-plant\n    nice: -5\n"),
            "test.yaml:4: processes[0].nice: applies to sched other and batch only; this process "
            "runs on 'fifo'");
  EXPECT_EQ(parse_error("processes:\n  - {name: p, command: x, sched: fast}\n"),
            "test.yaml:2: processes[0].sched: expected one of auto, other, batch, idle, fifo, rr, "
            "got 'fast'");
  EXPECT_EQ(parse_error("realtime:\n  controller_phase_us: 500\n  input_wait_us: 500\n"),
            "test.yaml:2: realtime.controller_phase_us: realtime.controller_phase_us + "
            "realtime.input_wait_us = 1000 us must be below the period plant.dt_s = 1000 us: the "
            "answer must leave before the plant's next tick");
  EXPECT_NO_THROW(parse_scenario(
      "plant:\n  dt_s: 0.002\ncontroller:\n  rate_hz: 500\nrealtime:\n  controller_phase_us: 500\n"
      "  input_wait_us: 500\n",
      "t.yaml"));
}

// The plant's start-up count comes from the graph, not from a hand-kept number: the
// recorders, observers and controllers of the process list, plus the readers outside it.
TEST(Loader, StateReadersAreCountedFromTheProcessList) {
  const Scenario graph = parse_scenario(
      "processes:\n"
      "  - {name: recorder, command: uvms-recorder}\n"
      "  - {name: plant, command: uvms-plant}\n"
      "  - {name: observer, command: /usr/bin/uvms-observer}\n"
      "  - {name: controller, command: uvms-controller}\n"
      "  - {name: optimizer, command: uvms-optimizer}\n",
      "t.yaml");
  EXPECT_EQ(state_readers_in_graph(graph), 3u);
  const Scenario with_tool = parse_scenario(
      "plant:\n  extra_state_readers: 2\nprocesses:\n"
      "  - {name: plant, command: uvms-plant}\n  - {name: c, command: uvms-controller}\n",
      "t.yaml");
  EXPECT_EQ(state_readers_in_graph(with_tool), 3u);
  EXPECT_EQ(state_readers_in_graph(parse_scenario("seed: 1\n", "t.yaml")), 1u);  // by hand
  EXPECT_NE(parse_error("plant:\n  start_state_readers: 3\n").find("start_state_readers"),
            std::string::npos);
}


// DESIGN.md section 10.6: bad network configuration is one line with file:line.
TEST(Loader, NetworkConfigurationIsCheckedWithItsLine) {
  const std::string two_hosts =
      "hosts:\n"
      "  - {name: sim, address: 10.231.0.1}\n"
      "  - {name: ctl, address: 10.231.0.2}\n";
  const std::string procs =
      "processes:\n"
      "  - {name: plant, command: uvms-plant, host: sim}\n"
      "  - {name: controller, command: uvms-controller, host: ctl}\n";
  const Scenario ok = parse_scenario(two_hosts + procs, "t.yaml");
  EXPECT_EQ(ok.hosts.size(), 2u);
  // A host named by no process.
  const std::string unused = parse_error(two_hosts + "  - {name: spare, address: 10.231.0.3}\n" + procs);
  EXPECT_NE(unused.find("test.yaml:4"), std::string::npos) << unused;
  EXPECT_NE(unused.find("'spare' runs no process"), std::string::npos) << unused;
  // A process on no host, and one on an unknown host.
  const std::string none = parse_error(two_hosts + procs + "  - {name: observer, command: uvms-observer}\n");
  EXPECT_NE(none.find("processes[2].host"), std::string::npos) << none;
  EXPECT_NE(none.find("runs on no host"), std::string::npos) << none;
  const std::string unknown = parse_error(two_hosts + procs + "  - {name: x, command: uvms-observer, host: sea}\n");
  EXPECT_NE(unknown.find("unknown host 'sea' (hosts: ctl, sim)"), std::string::npos) << unknown;
  // host: without hosts:, an unknown interface, a bad address, server discovery on Cyclone.
  EXPECT_NE(parse_error("processes:\n  - {name: a, command: uvms-plant, host: sim}\n").find("has no hosts:"),
            std::string::npos);
  const std::string iface = parse_error("dds:\n  interfaces: [no-such-if0]\n");
  EXPECT_NE(iface.find("test.yaml:2"), std::string::npos) << iface;
  EXPECT_NE(iface.find("unknown interface 'no-such-if0' (this host has: "), std::string::npos) << iface;
  EXPECT_NE(parse_error("hosts:\n  - {name: a, address: 10.0.0.300}\n").find("not an IPv4 address"),
            std::string::npos);
  EXPECT_NE(parse_error("dds:\n  peers: [example.org]\n").find("'example.org' is not an IPv4"),
            std::string::npos);
  EXPECT_NE(parse_error("dds:\n  discovery: server\nprocesses:\n  - {name: a, command: uvms-plant}\n")
                .find("Cyclone cannot be a client"),
            std::string::npos);
  EXPECT_NE(parse_error("dds:\n  discovery_server: 10.0.0.1:99999\n").find("ADDRESS[:PORT]"),
            std::string::npos);
}

// The network a participant gets: loopback by default, interface names resolved, peers
// default to the interfaces, and on --host the host's address with every host as a peer.
TEST(Loader, NetworkPlanResolvesNamesAndHosts) {
  const NetworkPlan d = network_plan(parse_scenario("seed: 1\n", "t.yaml"));
  EXPECT_EQ(d.interfaces, std::vector<std::string>{"127.0.0.1"});
  EXPECT_EQ(d.peers, d.interfaces);
  EXPECT_FALSE(d.server);
  EXPECT_EQ(d.participants, 32);  // the probe range of today's loopback graphs
  const NetworkPlan lo = network_plan(parse_scenario("dds:\n  interfaces: [lo]\n", "t.yaml"));
  EXPECT_EQ(lo.interfaces, std::vector<std::string>{"127.0.0.1"});
  const Scenario s = parse_scenario(
      "dds:\n  vendor: fastdds\n  discovery: server\n  peers: [192.0.2.9]\n"
      "hosts:\n  - {name: sim, address: 10.231.0.1}\n  - {name: ctl, address: 10.231.0.2}\n"
      "processes:\n  - {name: recorder, command: uvms-recorder, host: ctl}\n"
      "  - {name: plant, command: uvms-plant, host: sim}\n",
      "t.yaml");
  const Scenario on_sim = scenario_for_host(s, "sim");
  EXPECT_EQ(on_sim.dds.interfaces, std::vector<std::string>{"10.231.0.1"});
  EXPECT_EQ(on_sim.dds.peers, (std::vector<std::string>{"192.0.2.9", "10.231.0.1", "10.231.0.2"}));
  EXPECT_EQ(on_sim.dds.discovery_server, "10.231.0.2:11811");  // the recorder's host
  EXPECT_EQ(on_sim.processes.size(), 2u);                      // the whole graph stays
  const NetworkPlan p = network_plan(on_sim);
  EXPECT_TRUE(p.server);
  EXPECT_EQ(p.server_address, "10.231.0.2");
  EXPECT_EQ(p.server_port, 11811);
  EXPECT_THROW(scenario_for_host(s, "sea"), ConfigError);
  // A fleet-sized graph probes more participant indices than 32.
  std::string many = "processes:\n";
  for (int i = 0; i < 40; ++i) many += "  - {name: p" + std::to_string(i) + ", command: uvms-plant}\n";
  EXPECT_EQ(network_plan(parse_scenario(many, "t.yaml")).participants, 40 + 1 + 8);
}

}  // namespace
}  // namespace uvms::config
