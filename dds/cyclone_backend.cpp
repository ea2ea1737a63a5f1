// Cyclone DDS 0.10 backend of the dds/ layer, on its C API and the idlc types.
//
// Samples cross between the fastddsgen C++ types the nodes use and the idlc C structs Cyclone
// serialises, member by member (uvms_cyclone.hpp, generated from the IDL), through a stack
// buffer: no allocation of ours on the write or take path. Both vendors write XCDR1, so a
// Cyclone participant and a Fast DDS one share a domain.
//
// Reception path as in the Fast DDS backend: a listener bumps a generation counter and
// notifies a condition variable; wait() sleeps on it.
//
// What Cyclone does not expose: the writer's sequence number of a sample (SampleMeta::sequence
// is 0, "unknown") and its reception time: each reader's listener takes its samples as they
// are delivered, on the receive thread, into a queue that records it (CycloneReader).

#include <dds/dds.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <unordered_map>

#include "dds/backend.hpp"
#include "dds/security.hpp"
#include "uvms_cyclone.hpp"

namespace uvms::dds::detail {
namespace {

namespace cy = uvms::msg::cyclone;

std::string why(dds_return_t rc) { return dds_strretcode(rc); }

// The Cyclone domains of this process: one dds_create_domain per domain id, with the first
// participant's configuration, deleted with its last participant.
class Domains {
 public:
  void acquire(int id, const std::string& config) {
    std::lock_guard lk(m_);
    auto& d = domains_[id];
    if (d.refs == 0) {
      const dds_entity_t e = dds_create_domain(static_cast<dds_domainid_t>(id), config.c_str());
      if (e < 0) {
        domains_.erase(id);
        throw DdsError("cannot create Cyclone DDS domain " + std::to_string(id) + " from '" +
                       config.substr(0, config.find(',')) + "' and its network: " + why(e) +
                       " (Cyclone logged the details)");
      }
      d.entity = e;
    }
    ++d.refs;
  }
  void release(int id) {
    std::lock_guard lk(m_);
    auto it = domains_.find(id);
    if (it == domains_.end()) return;
    if (--it->second.refs == 0) {
      dds_delete(it->second.entity);
      domains_.erase(it);
    }
  }

 private:
  struct Domain {
    dds_entity_t entity = 0;
    int refs = 0;
  };
  std::mutex m_;
  std::map<int, Domain> domains_;
};
Domains& domains() {
  static Domains d;
  return d;
}

// Our configuration first, then the user's $CYCLONEDDS_URI: Cyclone applies the sources in
// order, so a setting of the user's wins over ours.
std::string domain_config(const std::filesystem::path& file, const Network& network) {
  if (file.empty()) {
    throw DdsError("dds.vendor cyclonedds needs its configuration file (dds.cyclone_config_file)");
  }
  if (!std::filesystem::exists(file)) {
    throw DdsError("Cyclone DDS configuration file '" + file.string() + "' does not exist");
  }
  // The file, then the network generated from the options (the file has none), then the user.
  std::string config = "file://" + std::filesystem::absolute(file).string() + "," +
                       cyclone_network_xml(network);
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    config += ",";
    config += uri;
  }
  return config;
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
struct ListenerDeleter {
  void operator()(dds_listener_t* l) const { dds_delete_listener(l); }
};

std::unique_ptr<dds_qos_t, QosDeleter> make_qos(const EndpointQos& e,
                                                const EndpointOptions& options) {
  std::unique_ptr<dds_qos_t, QosDeleter> q(dds_create_qos());
  dds_qset_reliability(q.get(), e.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       e.max_blocking.count());
  dds_qset_durability(q.get(),
                      e.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), e.keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                   e.keep_all ? 1 : e.depth);
  dds_qset_resource_limits(q.get(), e.max_samples, e.max_instances, e.max_samples_per_instance);
  const auto deadline = options.deadline.count() > 0 ? options.deadline : e.deadline;
  dds_qset_deadline(q.get(), deadline.count() > 0 ? deadline.count() : DDS_INFINITY);
  dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q.get(), 1, &xcdr1);
  return q;
}

const cy::Type& type_of(const TopicKey& key) {
  const cy::Type* t = cy::find_type(key.type_name);
  if (t == nullptr) {
    throw DdsError("no Cyclone DDS type support for '" + std::string(key.type_name) + "'");
  }
  return *t;
}

}  // namespace

class CycloneParticipant final : public ParticipantImpl {
 public:
  explicit CycloneParticipant(const Participant::Options& o) : ParticipantImpl(o) {
    if (!std::filesystem::exists(o.profiles_file)) {
      throw DdsError("DDS profiles file '" + o.profiles_file.string() + "' does not exist");
    }
    domains().acquire(o.domain, domain_config(o.cyclone_config_file, o.network));
    std::unique_ptr<dds_qos_t, QosDeleter> q(dds_create_qos());
    dds_qset_entity_name(q.get(), o.name.c_str());
    if (!o.user_data.empty()) dds_qset_userdata(q.get(), o.user_data.data(), o.user_data.size());
    if (!o.security_dir.empty()) {
      // All fifteen are required (a missing one fails without a message). The Debian build
      // finds the plugin libraries by these names in its own folder.
      const SecurityFiles f = security_files(o.security_dir, o.security_identity);
      auto set = [&](const char* k, const std::string& v) { dds_qset_prop(q.get(), k, v.c_str()); };
      set("dds.sec.auth.library.path", "dds_security_auth");
      set("dds.sec.auth.library.init", "init_authentication");
      set("dds.sec.auth.library.finalize", "finalize_authentication");
      set("dds.sec.crypto.library.path", "dds_security_crypto");
      set("dds.sec.crypto.library.init", "init_crypto");
      set("dds.sec.crypto.library.finalize", "finalize_crypto");
      set("dds.sec.access.library.path", "dds_security_ac");
      set("dds.sec.access.library.init", "init_access_control");
      set("dds.sec.access.library.finalize", "finalize_access_control");
      set("dds.sec.auth.identity_ca", file_uri(f.ca));
      set("dds.sec.auth.identity_certificate", file_uri(f.certificate));
      set("dds.sec.auth.private_key", file_uri(f.key));
      set("dds.sec.access.permissions_ca", file_uri(f.ca));
      set("dds.sec.access.governance", file_uri(f.governance));
      set("dds.sec.access.permissions", file_uri(f.permissions));
    }
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(o.domain), q.get(), nullptr);
    if (participant_ < 0) {
      domains().release(o.domain);
      throw DdsError("cannot create a Cyclone DDS participant on domain " +
                     std::to_string(o.domain) + ": " + why(participant_));
    }
    dds_get_guid(participant_, &guid_);
    participants_ =
        dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr);
    if (o.track_discovery) {
      publications_ =
          dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
      subscriptions_ =
          dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
    }
  }
  ~CycloneParticipant() override {
    dds_delete(participant_);
    domains().release(options_.domain);
  }

  WriterImpl* make_writer(const TopicKey& key, std::string_view profile,
                          const EndpointOptions& options) override;
  ReaderImpl* make_reader(const TopicKey& key, std::string_view profile,
                          std::function<void(ReaderImpl&)> on_data,
                          const EndpointOptions& options) override;

  std::vector<Participant::DiscoveredTopic> discovered_topics() const override {
    std::map<std::string, Participant::DiscoveredTopic> by_name;
    auto count = [&](dds_entity_t reader, bool writers) {
      if (reader <= 0) return;
      constexpr int kMax = 1024;
      void* samples[kMax] = {nullptr};
      dds_sample_info_t infos[kMax];
      const int n = dds_read(reader, samples, infos, kMax, kMax);
      for (int i = 0; i < n; ++i) {
        const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
        if (std::equal(std::begin(e->participant_key.v), std::end(e->participant_key.v),
                       std::begin(guid_.v))) {
          continue;  // our own endpoints
        }
        auto& t = by_name[e->topic_name];
        t.name = e->topic_name;
        t.type_name = e->type_name;
        (writers ? t.writers : t.readers) += 1;
      }
      if (n > 0) dds_return_loan(reader, samples, n);
    };
    count(publications_, true);
    count(subscriptions_, false);
    std::vector<Participant::DiscoveredTopic> out;
    for (auto& [name, t] : by_name) out.push_back(t);
    return out;
  }

  std::optional<std::string> peer_user_data(const Guid& g) const override {
    if (std::equal(g.begin(), g.begin() + 12, std::begin(guid_.v))) return options_.user_data;
    if (participants_ <= 0) return std::nullopt;
    constexpr int kMax = 256;
    void* samples[kMax] = {nullptr};
    dds_sample_info_t infos[kMax];
    std::lock_guard lk(peers_m_);  // one loan at a time
    const int n = dds_read(participants_, samples, infos, kMax, kMax);
    std::optional<std::string> out;
    for (int i = 0; i < n && !out; ++i) {
      const auto* e = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
      if (!std::equal(g.begin(), g.begin() + 12, std::begin(e->key.v))) continue;
      void* value = nullptr;
      size_t size = 0;
      out.emplace();
      if (e->qos != nullptr && dds_qget_userdata(e->qos, &value, &size) && value != nullptr) {
        out->assign(static_cast<const char*>(value), size);
      }
      dds_free(value);
    }
    if (n > 0) dds_return_loan(participants_, samples, n);
    return out;
  }

  dds_entity_t topic(const TopicKey& key) {
    std::lock_guard lk(m_);
    const std::string name(key.topic);
    if (auto it = topics_.find(name); it != topics_.end()) return it->second;
    const dds_entity_t t =
        dds_create_topic(participant_, type_of(key).descriptor, name.c_str(), nullptr, nullptr);
    if (t < 0) throw DdsError("cannot create Cyclone DDS topic '" + name + "': " + why(t));
    topics_.emplace(name, t);
    return t;
  }

  EndpointQos qos(std::string_view profile, bool writer) {
    std::lock_guard lk(m_);
    const auto k = std::make_pair(std::string(profile), writer);
    if (auto it = qos_.find(k); it != qos_.end()) return it->second;
    return qos_.emplace(k, read_endpoint_qos(options_.profiles_file, profile, writer))
        .first->second;
  }

  dds_entity_t participant_ = 0;

 private:
  dds_guid_t guid_{};
  dds_entity_t participants_ = 0;  // DCPSParticipant: the peers' USER_DATA
  mutable std::mutex peers_m_;
  dds_entity_t publications_ = 0;
  dds_entity_t subscriptions_ = 0;
  std::mutex m_;
  std::map<std::string, dds_entity_t> topics_;
  std::map<std::pair<std::string, bool>, EndpointQos> qos_;
};

class CycloneWriter final : public WriterImpl {
 public:
  CycloneWriter(CycloneParticipant& p, const TopicKey& key, std::string_view profile,
                const EndpointOptions& options)
      : p_(p), waitable_(p.shutdown_), type_(type_of(key)) {
    const dds_entity_t t = p.topic(key);
    const auto qos = make_qos(p.qos(profile, true), options);
    std::unique_ptr<dds_listener_t, ListenerDeleter> l(dds_create_listener(this));
    dds_lset_publication_matched(l.get(), &CycloneWriter::on_matched);
    dds_lset_offered_deadline_missed(l.get(), &CycloneWriter::on_deadline);
    p.add(&waitable_);
    writer_ = dds_create_writer(p.participant_, t, qos.get(), l.get());
    if (writer_ < 0) {
      p.remove(&waitable_);
      throw DdsError("cannot create a Cyclone DDS writer on '" + std::string(key.topic) +
                     "' with profile '" + std::string(profile) + "': " + why(writer_));
    }
  }
  ~CycloneWriter() override {
    dds_delete(writer_);  // waits for running listeners
    p_.remove(&waitable_);
  }

  bool write(const void* sample) override {
    alignas(std::max_align_t) unsigned char buf[cy::kMaxCSize];
    type_.to_c(sample, buf);
    return dds_write(writer_, buf) == DDS_RETCODE_OK;
  }
  std::size_t matched() const override { return matched_; }
  WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout, [&] { return matched_ >= n; });
  }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return dds_wait_for_acks(writer_, timeout.count()) == DDS_RETCODE_OK;
  }
  std::uint64_t deadline_missed() const override { return deadline_missed_; }

 private:
  static void on_matched(dds_entity_t, const dds_publication_matched_status_t s, void* arg) {
    auto* w = static_cast<CycloneWriter*>(arg);
    w->matched_ = s.current_count;
    w->waitable_.notify();
  }
  static void on_deadline(dds_entity_t, const dds_offered_deadline_missed_status_t s, void* arg) {
    static_cast<CycloneWriter*>(arg)->deadline_missed_ = s.total_count;
  }

  CycloneParticipant& p_;
  Waitable waitable_;
  const cy::Type& type_;
  dds_entity_t writer_ = 0;
  std::atomic<std::size_t> matched_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
};

class CycloneReader final : public ReaderImpl {
 public:
  CycloneReader(CycloneParticipant& p, const TopicKey& key, std::string_view profile,
                std::function<void(ReaderImpl&)> on_data, const EndpointOptions& options)
      : p_(p), waitable_(p.shutdown_), type_(type_of(key)), on_data_(std::move(on_data)) {
    const dds_entity_t t = p.topic(key);
    const EndpointQos eq = p.qos(profile, false);
    keep_last_ = !eq.keep_all;
    // The queue holds what the history would: depth samples (keep last), else up to kMaxQueue.
    const std::size_t capacity = std::clamp<std::size_t>(
        keep_last_ ? static_cast<std::size_t>(eq.depth) : kMaxQueue, 1, kMaxQueue);
    slots_.resize(capacity * type_.c_size);
    scratch_.resize(type_.c_size);
    queue_.resize(capacity);
    const auto qos = make_qos(eq, options);
    std::unique_ptr<dds_listener_t, ListenerDeleter> l(dds_create_listener(this));
    dds_lset_data_available(l.get(), &CycloneReader::on_data_available);
    dds_lset_subscription_matched(l.get(), &CycloneReader::on_matched);
    dds_lset_sample_lost(l.get(), &CycloneReader::on_lost);
    dds_lset_requested_deadline_missed(l.get(), &CycloneReader::on_deadline);
    p.add(&waitable_);
    const dds_entity_t r = dds_create_reader(p.participant_, t, qos.get(), l.get());
    if (r < 0) {
      p.remove(&waitable_);
      throw DdsError("cannot create a Cyclone DDS reader on '" + std::string(key.topic) +
                     "' with profile '" + std::string(profile) + "': " + why(r));
    }
    dds_entity_t none = 0;
    reader_.compare_exchange_strong(none, r);
    any_ = dds_create_readcondition(r, DDS_ANY_STATE);
  }
  ~CycloneReader() override {
    dds_delete(reader());  // and its read condition; waits for running listeners
    p_.remove(&waitable_);
  }

  bool take_next(void* sample) override {
    Entry e;
    return pop(sample, e);
  }
  bool take_next(void* sample, SampleMeta& meta) override {
    Entry e;
    if (!pop(sample, e)) return false;
    meta.writer = writer_guid(e.writer);
    meta.sequence = 0;  // Cyclone does not expose the writer's sequence number
    meta.source_ns = e.source;
    meta.reception_ns = e.received;
    return true;
  }
  std::uint64_t unread() override {
    std::uint64_t n;
    {
      std::lock_guard lk(m_);
      n = count_;
    }
    // What the queue had no room for, still in the reader (rare: a reader far behind).
    return n + (dds_triggered(any_) > 0 ? 1 : 0);
  }
  WaitResult wait_data(std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout, [&] {
      {
        std::lock_guard lk(m_);
        if (count_ > 0) return true;
      }
      return dds_triggered(any_) > 0;
    });
  }
  std::size_t matched() const override { return matched_; }
  WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout, [&] { return matched_ >= n; });
  }
  std::uint64_t lost() const override { return lost_; }
  std::uint64_t deadline_missed() const override { return deadline_missed_; }
 private:
  // The receive queue: the listener takes every sample as it is delivered (on the receive
  // thread) into a preallocated ring of idlc structs, stamped with its reception time, which
  // Cyclone does not record. Keep-last readers drop their oldest when full, as the history
  // would; keep-all readers leave what does not fit in the reader, so that its resource limits
  // still hold back a fast writer (those samples get their take time).
  struct Entry {
    dds_instance_handle_t writer = 0;
    dds_time_t source = 0;
    std::int64_t received = 0;
  };
  static constexpr std::size_t kMaxQueue = 1024;

  dds_entity_t reader() const { return reader_.load(); }
  unsigned char* slot(std::size_t i) { return &slots_[i * type_.c_size]; }

  // Called with m_ held: takes from the reader into the queue while there is room.
  void fill(dds_entity_t rd) {
    dds_sample_info_t info;
    const std::int64_t now = dds_time();
    for (;;) {
      const bool full = count_ == queue_.size();
      if (full && !keep_last_) return;
      // Into a free slot; when full (keep last), into scratch, then over the oldest.
      const std::size_t at = full ? head_ : (head_ + count_) % queue_.size();
      void* samples[1] = {full ? scratch_.data() : slot(at)};
      if (dds_take(rd, samples, &info, 1, 1) <= 0) return;
      if (!info.valid_data) continue;  // dispose/unregister notifications
      if (full) std::memcpy(slot(at), scratch_.data(), type_.c_size);
      queue_[at] = {info.publication_handle, info.source_timestamp, now};
      if (full) {
        head_ = (head_ + 1) % queue_.size();
      } else {
        ++count_;
      }
    }
  }

  bool pop(void* sample, Entry& e) {
    std::lock_guard lk(m_);
    if (count_ == 0) fill(reader());  // samples the listener has not seen yet
    if (count_ == 0) return false;
    type_.from_c(slot(head_), sample);
    e = queue_[head_];
    head_ = (head_ + 1) % queue_.size();
    --count_;
    if (!keep_last_) fill(reader());  // room again: what the queue left in the reader
    return true;
  }

  Guid writer_guid(dds_instance_handle_t h) {
    {
      std::lock_guard lk(guids_m_);
      if (auto it = guids_.find(h); it != guids_.end()) return it->second;
    }
    Guid g{};
    if (dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader(), h)) {
      std::copy(std::begin(e->key.v), std::end(e->key.v), g.begin());
      dds_builtintopic_free_endpoint(e);
      std::lock_guard lk(guids_m_);
      guids_.emplace(h, g);  // an unknown writer stays uncached: asked again next time
    }
    return g;
  }

  static CycloneReader* self(dds_entity_t rd, void* arg) {
    auto* r = static_cast<CycloneReader*>(arg);
    // A listener can run before dds_create_reader has returned: its entity is the reader.
    dds_entity_t none = 0;
    r->reader_.compare_exchange_strong(none, rd);
    return r;
  }
  static void on_data_available(dds_entity_t rd, void* arg) {
    auto* r = self(rd, arg);
    {
      std::lock_guard lk(r->m_);
      r->fill(rd);
    }
    if (r->on_data_) {
      std::lock_guard lk(r->dispatch_m_);
      r->on_data_(*r);
    }
    r->waitable_.notify();
  }
  static void on_matched(dds_entity_t rd, const dds_subscription_matched_status_t s, void* arg) {
    auto* r = self(rd, arg);
    r->matched_ = s.current_count;
    r->waitable_.notify();
  }
  static void on_lost(dds_entity_t rd, const dds_sample_lost_status_t s, void* arg) {
    self(rd, arg)->lost_ = s.total_count;
  }
  static void on_deadline(dds_entity_t rd, const dds_requested_deadline_missed_status_t s,
                          void* arg) {
    self(rd, arg)->deadline_missed_ = s.total_count;
  }

  CycloneParticipant& p_;
  Waitable waitable_;
  const cy::Type& type_;
  bool keep_last_ = true;
  std::mutex m_;  // the queue
  std::vector<unsigned char> slots_;
  std::vector<unsigned char> scratch_;
  std::vector<Entry> queue_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::function<void(ReaderImpl&)> on_data_;
  std::mutex dispatch_m_;
  std::atomic<dds_entity_t> reader_{0};
  dds_entity_t any_ = 0;
  std::mutex guids_m_;
  std::unordered_map<dds_instance_handle_t, Guid> guids_;
  std::atomic<std::size_t> matched_{0};
  std::atomic<std::uint64_t> lost_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
};

WriterImpl* CycloneParticipant::make_writer(const TopicKey& key, std::string_view profile,
                                            const EndpointOptions& options) {
  return new CycloneWriter(*this, key, profile, options);
}
ReaderImpl* CycloneParticipant::make_reader(const TopicKey& key, std::string_view profile,
                                            std::function<void(ReaderImpl&)> on_data,
                                            const EndpointOptions& options) {
  return new CycloneReader(*this, key, profile, std::move(on_data), options);
}

std::unique_ptr<ParticipantImpl> make_cyclonedds_participant(const Participant::Options& o) {
  return std::make_unique<CycloneParticipant>(o);
}

}  // namespace uvms::dds::detail
