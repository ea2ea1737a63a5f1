#include "recorder/bag.hpp"

#include <sqlite3.h>

#include <cstdio>
#include <ctime>

namespace uvms::bag {

namespace {
// sqlite3_column_text is NULL for a NULL value.
std::string text_or_empty(const unsigned char* t) {
  return t == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(t));
}
}  // namespace

namespace {

std::string err(sqlite3* db) { return db ? sqlite3_errmsg(db) : "out of memory"; }

struct Stmt {
  Stmt(sqlite3* db, const char* sql, const std::filesystem::path& path) {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK) {
      throw BagError(path.string() + ": " + err(db));
    }
  }
  ~Stmt() { sqlite3_finalize(s); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  sqlite3_stmt* s = nullptr;
};

}  // namespace

std::string writer_hex(const std::array<std::uint8_t, 16>& w) {
  std::string out;
  char buf[3];
  for (auto b : w) {
    std::snprintf(buf, sizeof buf, "%02x", b);
    out += buf;
  }
  return out;
}

BagWriter::BagWriter(const std::filesystem::path& path) : path_(path) {
  if (std::filesystem::exists(path)) throw BagError(path.string() + ": already exists");
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string e = err(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw BagError(path.string() + ": cannot create: " + e);
  }
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)");
  exec("CREATE TABLE types(name TEXT PRIMARY KEY, idl TEXT NOT NULL)");
  exec(
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL, type TEXT NOT NULL, "
      "qos TEXT NOT NULL)");
  exec(
      "CREATE TABLE samples(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL REFERENCES "
      "topics(id), writer BLOB NOT NULL, seq INTEGER NOT NULL, source_ns INTEGER NOT NULL, "
      "receive_ns INTEGER NOT NULL, payload BLOB NOT NULL)");
  exec("CREATE INDEX samples_by_topic ON samples(topic_id, id)");
  set_meta("format", kFormat);
  const std::time_t now = std::time(nullptr);
  char t[32];
  std::strftime(t, sizeof t, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  set_meta("created_utc", t);
  set_meta("closed", "false");
  if (sqlite3_prepare_v2(
          db_,
          "INSERT INTO samples(topic_id, writer, seq, source_ns, receive_ns, payload) "
          "VALUES (?, ?, ?, ?, ?, ?)",
          -1, &insert_, nullptr) != SQLITE_OK) {
    throw BagError(path.string() + ": " + err(db_));
  }
}

BagWriter::~BagWriter() {
  try {
    flush();
  } catch (const BagError&) {  // nothing more can be done in a destructor
  }
  sqlite3_finalize(insert_);
  // A recording closed cleanly is one file: back from WAL to a rollback journal (this
  // checkpoints the WAL into the database and removes -wal and -shm).
  sqlite3_exec(db_, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr);
  sqlite3_close(db_);
}

void BagWriter::exec(const char* sql) {
  char* msg = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
    const std::string e = msg ? msg : err(db_);
    sqlite3_free(msg);
    throw BagError(path_.string() + ": " + e);
  }
}

void BagWriter::set_meta(const std::string& key, const std::string& value) {
  Stmt st(db_, "INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)", path_);
  sqlite3_bind_text(st.s, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, value.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) throw BagError(path_.string() + ": " + err(db_));
}

void BagWriter::add_type(const std::string& name, const std::string& idl) {
  Stmt st(db_, "INSERT OR REPLACE INTO types(name, idl) VALUES (?, ?)", path_);
  sqlite3_bind_text(st.s, 1, name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, idl.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) throw BagError(path_.string() + ": " + err(db_));
}

std::int64_t BagWriter::add_topic(const std::string& name, const std::string& type,
                                  const std::string& qos) {
  Stmt st(db_, "INSERT INTO topics(name, type, qos) VALUES (?, ?, ?)", path_);
  sqlite3_bind_text(st.s, 1, name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, type.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 3, qos.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) throw BagError(path_.string() + ": " + err(db_));
  return sqlite3_last_insert_rowid(db_);
}

void BagWriter::append(std::int64_t topic_id, const std::array<std::uint8_t, 16>& writer,
                       std::uint64_t seq, std::int64_t source_ns, std::int64_t receive_ns,
                       const std::uint8_t* payload, std::size_t size) {
  Row r;
  r.topic_id = topic_id;
  r.writer = writer;
  r.seq = seq;
  r.source_ns = source_ns;
  r.receive_ns = receive_ns;
  r.payload.assign(payload, payload + size);
  pending_.push_back(std::move(r));
}

std::size_t BagWriter::flush() {
  if (pending_.empty()) return 0;
  exec("BEGIN");
  for (const Row& r : pending_) {
    sqlite3_reset(insert_);
    sqlite3_bind_int64(insert_, 1, r.topic_id);
    sqlite3_bind_blob(insert_, 2, r.writer.data(), static_cast<int>(r.writer.size()),
                      SQLITE_STATIC);
    sqlite3_bind_int64(insert_, 3, static_cast<sqlite3_int64>(r.seq));
    sqlite3_bind_int64(insert_, 4, r.source_ns);
    sqlite3_bind_int64(insert_, 5, r.receive_ns);
    sqlite3_bind_blob(insert_, 6, r.payload.data(), static_cast<int>(r.payload.size()),
                      SQLITE_STATIC);
    if (sqlite3_step(insert_) != SQLITE_DONE) {
      const std::string e = err(db_);
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw BagError(path_.string() + ": " + e);
    }
    bytes_ += r.payload.size();
  }
  exec("COMMIT");
  const std::size_t n = pending_.size();
  written_ += n;
  pending_.clear();
  return n;
}

BagReader::BagReader(const std::filesystem::path& path) : path_(path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw BagError(path.string() + ": no such recording");
  }
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string e = err(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw BagError(path.string() + ": cannot open: " + e);
  }
  try {
    // A file shorter than its header says is truncated (unless the rest is in a WAL file).
    fs_check_size();
    const auto format = meta("format");
    if (!format) throw BagError(path.string() + ": is not a uvms recording (no format entry)");
    if (*format != kFormat) {
      throw BagError(path.string() + ": recording format '" + *format + "', this tool reads '" +
                     kFormat + "'");
    }
    Stmt st(db_, "SELECT id, name, type, qos FROM topics ORDER BY id", path_);
    int rc;
    while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
      TopicInfo t;
      t.id = sqlite3_column_int64(st.s, 0);
      // A NULL text is a damaged file, not a crash (found by fuzzing).
      const auto* name = sqlite3_column_text(st.s, 1);
      const auto* type = sqlite3_column_text(st.s, 2);
      if (name == nullptr || type == nullptr) {
        throw BagError(path.string() + ": is truncated or damaged: a topic without a name or type");
      }
      t.name = reinterpret_cast<const char*>(name);
      t.type = reinterpret_cast<const char*>(type);
      t.qos = text_or_empty(sqlite3_column_text(st.s, 3));
      topics_.push_back(std::move(t));
    }
    if (rc != SQLITE_DONE) throw BagError(path.string() + ": is truncated or damaged: " + err(db_));
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

BagReader::~BagReader() { sqlite3_close(db_); }

void BagReader::fs_check_size() const {
  std::filesystem::path wal = path_;
  wal += "-wal";
  if (std::filesystem::exists(wal)) return;
  sqlite3_stmt* s = nullptr;
  auto pragma = [&](const char* sql) -> std::int64_t {
    if (sqlite3_prepare_v2(db_, sql, -1, &s, nullptr) != SQLITE_OK) {
      const int code = sqlite3_errcode(db_);
      sqlite3_finalize(s);
      if (code == SQLITE_CORRUPT) throw BagError(path_.string() + ": is truncated or damaged");
      throw BagError(path_.string() + ": is not a uvms recording");
    }
    std::int64_t v = -1;
    const int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    if (rc == SQLITE_NOTADB) throw BagError(path_.string() + ": is not a uvms recording");
    return v;
  };
  const std::int64_t pages = pragma("PRAGMA page_count");
  const std::int64_t size = pragma("PRAGMA page_size");
  if (pages > 0 && size > 0 &&
      static_cast<std::int64_t>(std::filesystem::file_size(path_)) < pages * size) {
    throw BagError(path_.string() + ": is truncated (" +
                   std::to_string(std::filesystem::file_size(path_)) + " of " +
                   std::to_string(pages * size) + " bytes)");
  }
}

std::optional<std::string> BagReader::meta(const std::string& key) const {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT value FROM meta WHERE key = ?", -1, &s, nullptr) !=
      SQLITE_OK) {
    const int code = sqlite3_errcode(db_);
    sqlite3_finalize(s);
    if (code == SQLITE_NOTADB) throw BagError(path_.string() + ": is not a uvms recording");
    if (code == SQLITE_CORRUPT) throw BagError(path_.string() + ": is truncated or damaged");
    throw BagError(path_.string() + ": is not a uvms recording (" + err(db_) + ")");
  }
  sqlite3_bind_text(s, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  std::optional<std::string> out;
  const int rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) out = text_or_empty(sqlite3_column_text(s, 0));
  sqlite3_finalize(s);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
    throw BagError(path_.string() + ": is truncated or damaged: " + err(db_));
  }
  return out;
}

std::map<std::string, std::string> BagReader::all_meta() const {
  std::map<std::string, std::string> out;
  Stmt st(db_, "SELECT key, value FROM meta", path_);
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    out[text_or_empty(sqlite3_column_text(st.s, 0))] = text_or_empty(sqlite3_column_text(st.s, 1));
  }
  return out;
}

std::map<std::string, std::string> BagReader::types() const {
  std::map<std::string, std::string> out;
  Stmt st(db_, "SELECT name, idl FROM types", path_);
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    out[text_or_empty(sqlite3_column_text(st.s, 0))] = text_or_empty(sqlite3_column_text(st.s, 1));
  }
  return out;
}

const TopicInfo& BagReader::topic(const std::string& name) const {
  for (const auto& t : topics_) {
    if (t.name == name) return t;
  }
  std::string names;
  for (const auto& t : topics_) names += (names.empty() ? "" : ", ") + t.name;
  throw BagError(path_.string() + ": no topic '" + name + "' (recorded: " + names + ")");
}

std::uint64_t BagReader::count(std::int64_t topic_id) const {
  Stmt st(db_, "SELECT COUNT(*) FROM samples WHERE topic_id = ?", path_);
  sqlite3_bind_int64(st.s, 1, topic_id);
  if (sqlite3_step(st.s) != SQLITE_ROW) throw BagError(path_.string() + ": " + err(db_));
  return static_cast<std::uint64_t>(sqlite3_column_int64(st.s, 0));
}

void BagReader::for_each(std::optional<std::int64_t> topic_id,
                         const std::function<bool(const Row&)>& f) const {
  Stmt st(db_,
          topic_id
              ? "SELECT id, topic_id, writer, seq, source_ns, receive_ns, payload FROM samples "
                "WHERE topic_id = ? ORDER BY id"
              : "SELECT id, topic_id, writer, seq, source_ns, receive_ns, payload FROM samples "
                "ORDER BY id",
          path_);
  if (topic_id) sqlite3_bind_int64(st.s, 1, *topic_id);
  Row r;
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
    r.id = sqlite3_column_int64(st.s, 0);
    r.topic_id = sqlite3_column_int64(st.s, 1);
    const auto* w = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.s, 2));
    const int wn = sqlite3_column_bytes(st.s, 2);
    r.writer.fill(0);
    for (int i = 0; i < wn && i < 16; ++i) r.writer[static_cast<std::size_t>(i)] = w[i];
    r.seq = static_cast<std::uint64_t>(sqlite3_column_int64(st.s, 3));
    r.source_ns = sqlite3_column_int64(st.s, 4);
    r.receive_ns = sqlite3_column_int64(st.s, 5);
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.s, 6));
    r.payload.assign(p, p + sqlite3_column_bytes(st.s, 6));
    if (!f(r)) return;
  }
  if (rc != SQLITE_DONE) throw BagError(path_.string() + ": is truncated or damaged: " + err(db_));
}

}  // namespace uvms::bag
