#pragma once
// A recording (`run.db`): one SQLite file, written by uvms-recorder, read by uvms-bag.
// Pure library: SQLite only, no DDS types (payloads are opaque CDR bytes here).
//
// Schema (kFormat "uvms-bag 1"):
//   meta(key TEXT PRIMARY KEY, value TEXT)       format, created_utc, scenario (the resolved
//                                                YAML), domain, vendor, closed ("true" once the
//                                                recorder finished cleanly), recorder figures
//   types(name TEXT PRIMARY KEY, idl TEXT)       the IDL text of every recorded type
//   topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE, type TEXT, qos TEXT)
//   samples(id INTEGER PRIMARY KEY, topic_id INTEGER, writer BLOB(16), seq INTEGER,
//           source_ns INTEGER, receive_ns INTEGER, payload BLOB)
//     one row per received sample, in reception order (id); writer = the DDS writer GUID,
//     seq = its DDS sequence number, source_ns / receive_ns = DDS source and reception
//     timestamps (ns since 1970), payload = the serialized sample as on the wire.
// Writing: WAL journal, synchronous NORMAL; rows are buffered and committed in one
// transaction per flush() (the recorder flushes every recorder.flush_ms): a crash or SIGKILL
// loses at most the rows since the last flush and leaves a readable file.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace uvms::bag {

inline constexpr const char* kFormat = "uvms-bag 1";

/// Any failure to open, read or write a recording; what() is one line naming the file.
class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TopicInfo {
  std::int64_t id = 0;
  std::string name;  ///< e.g. uvms/state
  std::string type;  ///< IDL type name, e.g. uvms::State
  std::string qos;   ///< the reader profile it was recorded with
};

/// One recorded sample.
struct Row {
  std::int64_t id = 0;
  std::int64_t topic_id = 0;
  std::array<std::uint8_t, 16> writer{};
  std::uint64_t seq = 0;
  std::int64_t source_ns = 0;
  std::int64_t receive_ns = 0;
  std::vector<std::uint8_t> payload;
};

/// Writer GUID as 32 hex digits.
std::string writer_hex(const std::array<std::uint8_t, 16>& w);

class BagWriter {
 public:
  /// Creates path (its folder must exist); throws BagError if it exists or cannot be created.
  explicit BagWriter(const std::filesystem::path& path);
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  void set_meta(const std::string& key, const std::string& value);  ///< immediate
  void add_type(const std::string& name, const std::string& idl);   ///< immediate
  std::int64_t add_topic(const std::string& name, const std::string& type, const std::string& qos);
  /// Buffers one row (copied); committed by the next flush().
  void append(std::int64_t topic_id, const std::array<std::uint8_t, 16>& writer, std::uint64_t seq,
              std::int64_t source_ns, std::int64_t receive_ns, const std::uint8_t* payload,
              std::size_t size);
  /// Commits the buffered rows in one transaction; returns how many.
  std::size_t flush();
  std::size_t pending() const { return pending_.size(); }
  std::uint64_t rows_written() const { return written_; }
  std::uint64_t bytes_written() const { return bytes_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void exec(const char* sql);
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::vector<Row> pending_;
  std::uint64_t written_ = 0, bytes_ = 0;
};

class BagReader {
 public:
  /// Opens read-only; throws BagError ("... is not a uvms recording", "... is truncated or
  /// damaged") for a file that is not a readable recording.
  explicit BagReader(const std::filesystem::path& path);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::vector<TopicInfo>& topics() const { return topics_; }
  /// The topic of that name; throws BagError listing the recorded topics if there is none.
  const TopicInfo& topic(const std::string& name) const;
  std::optional<std::string> meta(const std::string& key) const;
  std::map<std::string, std::string> all_meta() const;
  /// IDL text by type name.
  std::map<std::string, std::string> types() const;
  std::uint64_t count(std::int64_t topic_id) const;
  /// Calls f for every row (of topic_id, or all topics if nullopt) in id order; stop early by
  /// returning false.
  void for_each(std::optional<std::int64_t> topic_id, const std::function<bool(const Row&)>& f) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  void fs_check_size() const;
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  std::vector<TopicInfo> topics_;
};

}  // namespace uvms::bag
