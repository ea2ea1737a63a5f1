#pragma once
// The uvms-bag subcommands as functions (info, export, diff, play, plot), so tests can call
// them; bag_main.cpp only parses arguments and turns exceptions into one-line errors.
//
// Errors: BagError (recorder/bag.hpp) for a file that is not a readable recording and
// InputError for other bad input (unknown topic, a payload that does not deserialize, bad
// arguments) both mean exit 2; anything else (DDS, a failing plot script) exit 1. Every
// what() is one line, starting with the file it is about.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dds/participant.hpp"
#include "recorder/bag.hpp"

namespace uvms::bag {

/// Bad input that is not an unreadable file: exit 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- info ------------------------------------------------------------------------------

struct WriterSummary {
  std::string guid;  ///< 32 hex digits
  std::uint64_t count = 0;
  std::uint64_t first_seq = 0;   ///< lowest DDS sequence number seen
  std::uint64_t last_seq = 0;    ///< highest
  std::uint64_t gaps = 0;        ///< sequence numbers in [first, last] never recorded
  std::uint64_t duplicates = 0;  ///< rows repeating a sequence number
};

struct TopicSummary {
  std::string name, type, qos;
  std::uint64_t samples = 0;
  std::uint64_t payload_bytes = 0;
  std::uint64_t gaps = 0, duplicates = 0;  ///< summed over writers
  std::vector<WriterSummary> writers;      ///< in order of first appearance
};

struct BagSummary {
  std::string path, format, created_utc;
  bool closed = false;                     ///< the recorder finished cleanly
  std::optional<std::string> scenario;     ///< the resolved scenario's name
  std::int64_t first_ns = 0, last_ns = 0;  ///< first / last receive_ns of any sample
  double duration_s = 0;
  std::uint64_t samples = 0, payload_bytes = 0;
  std::uint64_t file_bytes = 0;             ///< the file plus its WAL, if any
  std::map<std::string, std::string> meta;  ///< every other meta entry (not the scenario text)
  std::vector<TopicSummary> topics;
};

/// Reads every row once (throws BagError for a damaged file).
BagSummary summarize(const BagReader& bag);
std::string info_text(const BagSummary& s);
std::string info_json(const BagSummary& s);
/// The top-level `name:` of a scenario YAML text, unquoted, or nullopt.
std::optional<std::string> scenario_name(const std::string& yaml);

// ---- topic selection -------------------------------------------------------------------

/// `wanted` in order (each must be recorded: BagError listing the recorded ones otherwise),
/// or every recorded topic if wanted is empty.
std::vector<std::string> select_topics(const BagReader& bag,
                                       const std::vector<std::string>& wanted);
/// True if the topic catalogue (dds/topics.hpp) has this topic.
bool in_catalogue(std::string_view topic);

// ---- export ----------------------------------------------------------------------------

/// uvms/state -> uvms_state.csv
std::string csv_file_name(std::string_view topic);

struct ExportedTopic {
  std::string topic;
  std::filesystem::path file;
  std::uint64_t rows = 0;
};
struct ExportResult {
  std::vector<ExportedTopic> topics;
  std::vector<std::string> skipped;  ///< recorded topics outside the catalogue (not asked for)
};

/// One CSV per topic in dir (created): recv_ns,source_ns,writer_seq, then a column per field
/// (dds/fields.hpp), a row per sample in recording order. topics: as select_topics().
ExportResult export_csv(const BagReader& bag, const std::filesystem::path& dir,
                        const std::vector<std::string>& topics = {});

// ---- diff ------------------------------------------------------------------------------

/// Not compared unless named: health carries wall-clock times and pids. Within other topics
/// the wall-clock fields (uvms/gains solve_time_ms) are ignored.
inline constexpr std::string_view kDiffExcludedTopic = "uvms/health";

struct TopicDiff {
  enum class Kind { kIdentical, kDiffers, kOnlyInA, kOnlyInB };
  std::string topic;
  Kind kind = Kind::kIdentical;
  std::uint64_t samples_a = 0, samples_b = 0;
  std::optional<std::uint64_t> index;  ///< first differing sample: position in the topic (A)
  std::string instance;                ///< its key fields, e.g. "vehicle=0"
  std::vector<std::string> fields;     ///< names of the differing fields (format_sample lines)
  std::string report;                  ///< what uvms-bag diff prints for this topic
};

struct DiffResult {
  std::vector<TopicDiff> topics;
  bool identical() const;
  std::string text() const;
};

/// Compares, per topic, the payload sequence of every instance (the type's @key fields) in
/// recording order; writer GUIDs and timestamps are ignored. topics: the topics to compare
/// (each recorded in at least one file), empty = all except kDiffExcludedTopic.
DiffResult diff(const BagReader& a, const BagReader& b,
                const std::vector<std::string>& topics = {});

// ---- play ------------------------------------------------------------------------------

/// A stop request that wakes sleepers (set from the signal watcher thread).
class StopToken {
 public:
  void request();
  bool requested() const;
  /// Sleeps until t or a stop request; true if stopped.
  bool wait_until(std::chrono::steady_clock::time_point t) const;

 private:
  mutable std::mutex m_;
  mutable std::condition_variable cv_;
  bool stop_ = false;
};

struct PlayOptions {
  double rate = 1.0;                ///< 0: as fast as the readers acknowledge
  std::vector<std::string> topics;  ///< empty: every recorded catalogue topic
  double start_s = 0;               ///< skip samples before first + start_s
  bool loop = false;
  double wait_readers_s = 3.0;  ///< before starting, wait this long for readers on every topic
  int domain = 0;
  dds::Vendor vendor = dds::Vendor::kFastdds;
  std::filesystem::path profiles_file;
  std::filesystem::path cyclone_config_file{};  ///< vendor cyclonedds
  /// DDS Security: the identity "replay" of this folder (may write the recorded topics).
  std::filesystem::path security_dir{};
  std::ostream* progress = nullptr;  ///< progress lines, if set
  double progress_every_s = 5.0;
  std::uint64_t ack_every = 256;  ///< --rate 0: wait for acknowledgements every N samples
};

struct PlayResult {
  std::uint64_t samples = 0;         ///< written
  std::uint64_t failed = 0;          ///< writes the backend refused
  std::uint64_t loops = 0;           ///< complete passes
  bool stopped = false;              ///< ended by the stop token
  double seconds = 0;                ///< wall time of the play (after waiting for readers)
  std::vector<std::string> skipped;  ///< recorded topics outside the catalogue (not asked for)
};

/// Republishes the recorded samples with the catalogue's writer profiles (throws DdsError for
/// participant or writer problems, InputError for bad payloads).
PlayResult play(const BagReader& bag, const PlayOptions& o, const StopToken& stop);

// ---- plot ------------------------------------------------------------------------------

/// <dir of the executable>/../share/uvms/plots.py if it exists, else the source tree's
/// recorder/plots.py (which may not exist yet).
std::filesystem::path default_plot_script();

/// Exports the CSVs into out/csv and runs `python script out/csv out`; throws
/// std::runtime_error if the script is missing or fails.
void plot(const BagReader& bag, const std::filesystem::path& out,
          const std::filesystem::path& script = default_plot_script(),
          const std::filesystem::path& python = "/usr/bin/python3");

}  // namespace uvms::bag
