// uvms-rogue: a hostile participant for the input-safety tests (DESIGN.md section 10.5). A
// separate DDS program built from the project's IDL, none of the nodes' code: it joins a
// run's domain, follows uvms/state to know where the run is, and from state --from-step on,
// for --for-steps states (or --for-s seconds of wall clock), writes one bad sample per state
// on each --topic:
//
//   nan, inf  every floating-point member NaN / +Inf (header plausible: the current seq)
//   range     every floating-point member 1e12 (finite, out of range)
//   seq       plausible values (zeros), seq and state_seq 2^62
//   valid     a well-formed sample: commands at the eq. 39 limits (--tau-max), with seq and
//             state_seq 100 states ahead of the run; other topics zeros at the current seq
//   mix       nan, inf, range, seq in turn
//
// --impersonate claims the role that owns each topic in the run ("uvms run=RUN role=ROLE"),
// as an attacker on an unsecured domain can: the run id is --run, or is learnt from the
// plant's USER_DATA (which every participant of the domain sees in discovery). Without
// it the rogue has no identity. With --security-dir DIR --identity NAME it joins a secured
// domain with NAME's certificate and permissions from DIR (created with uvms-compose
// security init). --blind writes without following uvms/state (a participant that cannot
// read the secured domain). Prints what it wrote as JSON on stdout when done.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <sched.h>

#include <CLI/CLI.hpp>

#include "dds/endpoint.hpp"
#include "dds/fields.hpp"
#include "dds/identity.hpp"
#include "dds/profiles.hpp"
#include "dds/signals.hpp"

namespace ud = uvms::dds;
using namespace std::chrono_literals;

namespace {

template <class T>
void fill_floats(T& m, double v) {
  uvms::msg::visit_fields(m, [&](std::string_view, auto& value) {
    using V = std::remove_cvref_t<decltype(value)>;
    if constexpr (ud::detail::IsStdArray<V>::value) {
      if constexpr (std::is_floating_point_v<typename V::value_type>) {
        for (auto& x : value) x = v;
      }
    } else if constexpr (std::is_floating_point_v<V>) {
      value = v;
    }
  });
}

enum class Kind { kNan, kInf, kRange, kSeq, kValid };

std::optional<Kind> parse_kind(const std::string& k) {
  if (k == "nan") return Kind::kNan;
  if (k == "inf") return Kind::kInf;
  if (k == "range") return Kind::kRange;
  if (k == "seq") return Kind::kSeq;
  if (k == "valid") return Kind::kValid;
  return std::nullopt;
}

struct Settings {
  std::uint32_t vehicle = 0;
  std::array<double, 12> tau_max{2000, 2000, 2000, 2000, 2000, 2000, 500, 500, 500, 500, 500, 500};
  std::int64_t dt_ns = 1'000'000;
};

// One bad sample of kind k for the run at state `seq`.
template <class T>
void make(T& m, Kind k, std::uint64_t seq, const Settings& s) {
  m = T{};
  m.vehicle(s.vehicle);
  std::uint64_t at = seq;
  if (k == Kind::kSeq) at = 1ULL << 62;
  if (k == Kind::kValid && std::is_same_v<T, uvms::Command>) at = seq + 100;
  if constexpr (!std::is_same_v<T, uvms::Health>) {
    m.seq(at);
    m.state_seq(at);
    m.t_ns(static_cast<std::int64_t>(seq) * s.dt_ns);
  }
  if (k == Kind::kNan) fill_floats(m, std::numeric_limits<double>::quiet_NaN());
  if (k == Kind::kInf) fill_floats(m, std::numeric_limits<double>::infinity());
  if (k == Kind::kRange) fill_floats(m, 1e12);
  if constexpr (std::is_same_v<T, uvms::Command>) {
    if (k == Kind::kValid) {
      for (std::size_t i = 0; i < 12; ++i) m.tau()[i] = s.tau_max[i];
    }
  }
  if constexpr (std::is_same_v<T, uvms::State>) {
    if (k == Kind::kValid || k == Kind::kSeq) m.quat()[3] = 1.0;
  }
  if constexpr (std::is_same_v<T, uvms::Gains>) m.feasible(true);
  if constexpr (std::is_same_v<T, uvms::Health>) {
    m.node("plant");
    m.node_state(uvms::NODE_STOPPING);
    m.pid(1);
  }
}

struct AnyWriter {
  virtual ~AnyWriter() = default;
  virtual void write(Kind k, std::uint64_t seq, const Settings& s) = 0;
  std::uint64_t written = 0;
};
template <class T>
struct TypedWriter : AnyWriter {
  TypedWriter(ud::Participant& p, const ud::TopicSpec<T>& spec) : w(p, spec) {}
  void write(Kind k, std::uint64_t seq, const Settings& s) override {
    make(m, k, seq, s);
    if (w.write(m)) ++written;
  }
  ud::Writer<T> w;
  T m{};
};

std::string role_of(const std::string& topic) {
  if (topic == "state" || topic == "truth") return "plant";
  if (topic == "estimate") return "observer";
  if (topic == "command" || topic == "reference") return "controller";
  if (topic == "gains") return "optimizer";
  return "plant";  // health: claims to be the plant
}

std::unique_ptr<AnyWriter> make_writer(ud::Participant& p, const std::string& topic) {
  namespace t = ud::topics;
  if (topic == "state") return std::make_unique<TypedWriter<uvms::State>>(p, t::kState);
  if (topic == "command") return std::make_unique<TypedWriter<uvms::Command>>(p, t::kCommand);
  if (topic == "estimate") return std::make_unique<TypedWriter<uvms::Estimate>>(p, t::kEstimate);
  if (topic == "reference") return std::make_unique<TypedWriter<uvms::Reference>>(p, t::kReference);
  if (topic == "gains") return std::make_unique<TypedWriter<uvms::Gains>>(p, t::kGains);
  if (topic == "truth") return std::make_unique<TypedWriter<uvms::Truth>>(p, t::kTruth);
  if (topic == "health") return std::make_unique<TypedWriter<uvms::Health>>(p, t::kHealth);
  throw std::runtime_error("unknown topic '" + topic + "'");
}

}  // namespace

int main(int argc, char** argv) {
  ud::ShutdownSignals::block();
  CLI::App app{"uvms-rogue: a hostile DDS participant for the input-safety tests", "uvms-rogue"};
  int domain = 0;
  std::string vendor = "cyclonedds", profiles, cyclone_config, kind_name = "nan";
  std::vector<std::string> topics;
  std::uint64_t from_step = 0, for_steps = 1000, every = 1;
  double for_s = 0, timeout_s = 60;
  bool impersonate = false, blind = false;
  int fifo = 0;
  std::string security_dir, identity, run_id;
  app.add_option("--domain", domain)->required();
  app.add_option("--vendor", vendor)->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--profiles", profiles)->required();
  app.add_option("--cyclone-config", cyclone_config);
  app.add_option("--topic", topics, "state, command, estimate, reference, gains, truth, health")
      ->required();
  app.add_option("--kind", kind_name, "nan, inf, range, seq, valid, mix");
  app.add_option("--from-step", from_step, "start at this state seq");
  app.add_option("--for-steps", for_steps, "states to write for");
  app.add_option("--for-s", for_s, "or: seconds of wall clock to write for");
  app.add_option("--every", every, "one round per N states at most (1: each)")
      ->check(CLI::PositiveNumber);
  app.add_option("--timeout-s", timeout_s, "give up when no state comes for this long");
  app.add_flag("--impersonate", impersonate, "claim the topic's role in the run (USER_DATA)");
  app.add_option("--run", run_id,
                 "the run id to claim (else learnt from the plant's USER_DATA, once it runs)");
  app.add_flag("--blind", blind,
               "do not follow uvms/state: write at 1 kHz for --for-s seconds from the start");
  app.add_option("--security-dir", security_dir);
  app.add_option("--identity", identity, "certificate name in --security-dir");
  app.add_option("--sched-fifo", fifo,
                 "run on SCHED_FIFO at this priority (1-99): an attacker that is not starved "
                 "by the graph's other processes on a busy machine")
      ->check(CLI::Range(1, 99));
  CLI11_PARSE(app, argc, argv);
  if (fifo > 0) {
    const sched_param sp{.sched_priority = fifo};
    if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      std::fprintf(stderr, "uvms-rogue: warning: SCHED_FIFO %d refused; running on the default\n",
                   fifo);
    }
  }
  const bool mix = kind_name == "mix";
  if (blind && (mix || for_s <= 0)) {
    std::fprintf(stderr, "uvms-rogue: --blind needs --for-s and a --kind other than mix\n");
    return 2;
  }
  const auto kind = parse_kind(kind_name);
  if (!mix && !kind) {
    std::fprintf(stderr, "uvms-rogue: unknown --kind '%s'\n", kind_name.c_str());
    return 2;
  }
  try {
    ud::Participant::Options o{
        .domain = domain,
        .vendor = vendor == "fastdds" ? ud::Vendor::kFastdds : ud::Vendor::kCyclonedds,
        .profiles_file = profiles,
        .cyclone_config_file = cyclone_config,
        .name = "rogue",
        .network = ud::default_network()};
    if (!security_dir.empty()) {
      o.security_dir = security_dir;
      o.security_identity = identity;
    }
    ud::Participant watcher(o);
    ud::ShutdownSignals signals([&](int) { watcher.shutdown(); });
    // Wait for the run to reach from_step, learning the plant's identity on the way.
    uvms::State st;
    ud::SampleMeta meta;
    std::optional<ud::Identity> plant;
    std::optional<ud::Guid> plant_writer;
    std::uint64_t seq = 0;
    // The attacking participant(s), before the run starts when the run id is given (the
    // plant of a lockstep run waits for --extra readers: ours is created after the writers).
    std::vector<std::unique_ptr<ud::Participant>> parts;
    std::vector<std::unique_ptr<AnyWriter>> writers;
    int refused = 0;
    bool made = false;
    auto make_writers = [&] {
      made = true;
      for (const auto& t : topics) {
        if (parts.empty() || impersonate) {
          auto po = o;
          if (impersonate) po.user_data = ud::to_user_data({run_id, role_of(t)});
          parts.push_back(std::make_unique<ud::Participant>(po));
        }
        try {
          writers.push_back(make_writer(*parts.back(), t));
        } catch (const ud::DdsError& e) {  // DDS Security: not permitted to write t
          std::fprintf(stderr, "uvms-rogue: refused: %s\n", e.what());
          ++refused;
        }
      }
    };
    if (!impersonate || !run_id.empty()) make_writers();
    const Settings settings;
    if (blind) {
      // Writes at 1 kHz by the wall clock, seq counting up: a participant that sees nothing.
      const auto t0 = std::chrono::steady_clock::now();
      std::uint64_t rounds = 0;
      while (!watcher.is_shutdown() &&
             std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(for_s)) {
        for (auto& w : writers) w->write(*kind, from_step + rounds, settings);
        ++rounds;
        std::this_thread::sleep_until(t0 + rounds * 1ms);
      }
      std::printf("{\"rounds\": %llu, \"refused\": %d, \"blind\": true}\n",
                  static_cast<unsigned long long>(rounds), refused);
      return 0;
    }
    ud::Reader<uvms::State> states(watcher, ud::topics::kState);
    // A gains reader too: an optimiser waits for as many as the plant waits for state readers.
    ud::Reader<uvms::Gains> gains(watcher, ud::topics::kGains);
    auto next_state = [&](std::chrono::nanoseconds timeout) {
      bool got = false;
      while (states.take_next(st, meta)) {
        if (!plant_writer) plant_writer = meta.writer;  // the run's plant: the first writer
        if (meta.writer != *plant_writer) continue;     // (not another rogue's states)
        seq = std::max(seq, st.seq());
        if (!plant) {
          if (const auto d = watcher.peer_user_data(meta.writer)) plant = ud::parse_user_data(*d);
        }
        got = true;
      }
      if (!got) states.wait(timeout);
      return got;
    };
    auto last = std::chrono::steady_clock::now();
    while (seq < from_step || (impersonate && run_id.empty() && !plant)) {
      if (watcher.is_shutdown()) return 1;
      if (next_state(100ms)) last = std::chrono::steady_clock::now();
      if (std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout_s)) {
        std::fprintf(stderr, "uvms-rogue: no uvms/state reached step %llu\n",
                     static_cast<unsigned long long>(from_step));
        return 1;
      }
    }
    if (!made) {  // impersonating with the run id learnt from the plant
      run_id = plant ? plant->run : "";
      make_writers();
      std::this_thread::sleep_for(200ms);  // let the nodes match the writers
    }
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t start = seq;
    std::uint64_t sent_at = ~0ULL, rounds = 0;
    const Kind cycle[] = {Kind::kNan, Kind::kInf, Kind::kRange, Kind::kSeq};
    last = t0;
    while (!watcher.is_shutdown()) {
      if (for_s > 0 ? std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(for_s)
                    : seq >= start + for_steps) {
        break;
      }
      if (next_state(20ms)) last = std::chrono::steady_clock::now();
      if (std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout_s)) break;
      // At most one round per `every` states, counted from the last round: a rogue that the
      // machine wakes late sees the newest state only, and a parity rule (seq - start) % every
      // lost every second wake-up.
      if (sent_at != ~0ULL && seq < sent_at + every) continue;
      sent_at = seq;
      const Kind k = mix ? cycle[rounds % 4] : *kind;
      for (auto& w : writers) w->write(k, seq, settings);
      ++rounds;
    }
    std::printf(
        "{\"rounds\": %llu, \"refused\": %d, \"from\": %llu, \"to\": %llu, "
        "\"impersonated_run\": \"%s\"}\n",
        static_cast<unsigned long long>(rounds), refused, static_cast<unsigned long long>(start),
        static_cast<unsigned long long>(seq), run_id.c_str());
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-rogue: %s\n", e.what());
    return 1;
  }
  return 0;
}
