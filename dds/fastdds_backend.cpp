// Fast DDS 2.9 backend of the dds/ layer.
//
// Reception path: a DataReaderListener bumps a generation counter and notifies a condition
// variable; wait() sleeps on it. The listener never calls into the reader, and wait() never
// holds its mutex while calling Fast DDS, so the two cannot deadlock. (A WaitSet costs about
// 100 us more per sample in Fast DDS 2.9; see bench/README.md.)

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <vector>

#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/attributes/SubscriberAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "dds/backend.hpp"
#include "dds/security.hpp"
#include "uvmsPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace uvms::dds {
namespace detail {

#define UVMS_TYPE_FACTORY(Name)                                                                    \
  template <>                                                                                      \
  TypeFactory type_factory<uvms::Name>() {                                                         \
    return                                                                                         \
        []() -> void* { return static_cast<fdds::TopicDataType*>(new uvms::Name##PubSubType()); }; \
  }
UVMS_MSG_FOR_EACH_TYPE(UVMS_TYPE_FACTORY)
#undef UVMS_TYPE_FACTORY

namespace {

eprosima::fastrtps::Duration_t to_duration(std::chrono::nanoseconds ns) {
  const auto total = std::max<std::int64_t>(0, ns.count());
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(total / 1000000000),
                                        static_cast<std::uint32_t>(total % 1000000000));
}

// Loading the same XML twice makes Fast DDS log duplicate-profile errors: load each once.
void load_profiles_once(const std::filesystem::path& file) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::lock_guard lk(m);
  const std::string key = std::filesystem::weakly_canonical(file).string();
  if (loaded.count(key)) return;
  if (!std::filesystem::exists(file)) {
    throw DdsError("DDS profiles file '" + file.string() + "' does not exist");
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(key) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load DDS profiles from '" + file.string() +
                   "' (malformed XML or unknown element; Fast DDS logged the details)");
  }
  loaded.insert(key);
}

// The network part of a participant's QoS, from the profile generated for it
// (fastdds_network_xml), loaded once per distinct network.
fdds::DomainParticipantQos network_qos(const Network& n) {
  static std::mutex m;
  static std::map<std::string, std::string> loaded;  // XML -> profile name
  std::lock_guard lk(m);
  const std::string probe = fastdds_network_xml(n, "uvms_network");
  auto it = loaded.find(probe);
  if (it == loaded.end()) {
    const std::string name = "uvms_network_" + std::to_string(loaded.size());
    const std::string xml = fastdds_network_xml(n, name);
    if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_string(
            xml.c_str(), xml.size()) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot load the generated DDS network profile (Fast DDS logged why)");
    }
    it = loaded.emplace(probe, name).first;
  }
  fdds::DomainParticipantQos qos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          it->second, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("the generated DDS network profile '" + it->second + "' did not load");
  }
  return qos;
}

}  // namespace

namespace {
Guid to_guid(const eprosima::fastrtps::rtps::GUID_t& g) {
  Guid out{};
  std::copy(std::begin(g.guidPrefix.value), std::end(g.guidPrefix.value), out.begin());
  std::copy(std::begin(g.entityId.value), std::end(g.entityId.value), out.begin() + 12);
  return out;
}
}  // namespace

// Remembers remote participants' USER_DATA (Participant::peer_user_data) and, when tracking,
// remote endpoints by GUID (Participant::discovered_topics()).
class DiscoveryTracker : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveryTracker(bool endpoints) : endpoints_on_(endpoints) {}
  struct Endpoint {
    std::string topic;
    std::string type;
    bool writer;
  };
  void on_participant_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const auto prefix = PeerUserData::prefix_of(to_guid(info.info.m_guid));
    if (info.status == S::DISCOVERED_PARTICIPANT || info.status == S::CHANGED_QOS_PARTICIPANT) {
      const auto& v = info.info.m_userData.data_vec();
      peers_.set(prefix, std::string(v.begin(), v.end()));
    } else {
      peers_.erase(prefix);
    }
  }
  std::optional<std::string> peer_user_data(const Guid& g) const {
    return peers_.find(PeerUserData::prefix_of(g));
  }
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (!endpoints_on_) return;
    using S = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    update(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
           true, info.status == S::DISCOVERED_WRITER || info.status == S::CHANGED_QOS_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (!endpoints_on_) return;
    using S = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    update(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
           false, info.status == S::DISCOVERED_READER || info.status == S::CHANGED_QOS_READER);
  }
  std::vector<Participant::DiscoveredTopic> topics() const {
    std::lock_guard lk(m_);
    std::map<std::string, Participant::DiscoveredTopic> by_name;
    for (const auto& [guid, e] : endpoints_) {
      auto& t = by_name[e.topic];
      t.name = e.topic;
      t.type_name = e.type;
      (e.writer ? t.writers : t.readers) += 1;
    }
    std::vector<Participant::DiscoveredTopic> out;
    for (auto& [name, t] : by_name) out.push_back(t);
    return out;
  }

 private:
  void update(const eprosima::fastrtps::rtps::GUID_t& guid, std::string topic, std::string type,
              bool writer, bool alive) {
    std::ostringstream key;
    key << guid;
    std::lock_guard lk(m_);
    if (alive) {
      endpoints_[key.str()] = {std::move(topic), std::move(type), writer};
    } else {
      endpoints_.erase(key.str());
    }
  }
  bool endpoints_on_;
  PeerUserData peers_;
  mutable std::mutex m_;
  std::map<std::string, Endpoint> endpoints_;
};

class FastParticipant final : public ParticipantImpl {
 public:
  explicit FastParticipant(const Participant::Options& o) : ParticipantImpl(o) {
    load_profiles_once(o.profiles_file);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(o.profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("DDS participant profile '" + o.profile + "' not found in '" +
                     o.profiles_file.string() + "'");
    }
    qos.name(o.name);
    {  // interfaces, peers or discovery server: generated from o.network, not the file
      const fdds::DomainParticipantQos net = network_qos(o.network);
      qos.transport() = net.transport();
      auto& b = qos.wire_protocol().builtin;
      b.initialPeersList = net.wire_protocol().builtin.initialPeersList;
      b.discovery_config.discoveryProtocol = net.wire_protocol().builtin.discovery_config.discoveryProtocol;
      b.discovery_config.m_DiscoveryServers =
          net.wire_protocol().builtin.discovery_config.m_DiscoveryServers;
    }
    if (!o.user_data.empty()) {
      qos.user_data().data_vec(
          std::vector<eprosima::fastrtps::rtps::octet>(o.user_data.begin(), o.user_data.end()));
    }
    if (!o.security_dir.empty()) {
      // The builtin plugins by property (a misspelt plugin name would turn security off
      // without a word: these are the only values used).
      const SecurityFiles f = security_files(o.security_dir, o.security_identity);
      auto& props = qos.properties().properties();
      auto set = [&](const char* k, const std::string& v) { props.emplace_back(k, v); };
      set("dds.sec.auth.plugin", "builtin.PKI-DH");
      set("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(f.ca));
      set("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(f.certificate));
      set("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(f.key));
      set("dds.sec.access.plugin", "builtin.Access-Permissions");
      set("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(f.ca));
      set("dds.sec.access.builtin.Access-Permissions.governance", file_uri(f.governance));
      set("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(f.permissions));
      set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    }
    // The listener gets discovery only (mask none): every reader has a listener of its own.
    tracker_ = std::make_unique<DiscoveryTracker>(o.track_discovery);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(o.domain), qos,
                                               tracker_.get(), fdds::StatusMask::none());
    if (participant_ == nullptr) {
      if (!o.security_dir.empty()) {
        throw DdsError("cannot create a secured DDS participant '" + o.security_identity +
                       "' on domain " + std::to_string(o.domain) + " from " +
                       o.security_dir.string() +
                       " (its certificate, permissions or governance was refused: check them "
                       "with openssl smime -verify -CAfile ca.pem)");
      }
      throw DdsError("cannot create a DDS participant on domain " + std::to_string(o.domain) +
                     " with profile '" + o.profile + "'");
    }
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      participant_->delete_contained_entities();
      factory->delete_participant(participant_);
      throw DdsError("cannot create the DDS publisher/subscriber");
    }
  }

  ~FastParticipant() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  fdds::Topic* topic(const TopicKey& key) {
    std::lock_guard lk(m_);
    const std::string name(key.topic);
    if (auto it = topics_.find(name); it != topics_.end()) return it->second;
    const std::string type_name(key.type_name);
    if (participant_->find_type(type_name).empty()) {
      fdds::TypeSupport ts(static_cast<fdds::TopicDataType*>(key.factory()));
      if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
        throw DdsError("cannot register DDS type '" + type_name + "'");
      }
    }
    auto* t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw DdsError("cannot create DDS topic '" + name + "'");
    topics_.emplace(name, t);
    return t;
  }

  WriterImpl* make_writer(const TopicKey& key, std::string_view profile,
                          const EndpointOptions& options) override;
  ReaderImpl* make_reader(const TopicKey& key, std::string_view profile,
                          std::function<void(ReaderImpl&)> on_data,
                          const EndpointOptions& options) override;
  std::vector<Participant::DiscoveredTopic> discovered_topics() const override {
    return tracker_->topics();
  }
  std::optional<std::string> peer_user_data(const Guid& g) const override {
    const Guid own = to_guid(participant_->guid());
    if (std::equal(g.begin(), g.begin() + 12, own.begin())) return options_.user_data;
    return tracker_->peer_user_data(g);
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::unique_ptr<DiscoveryTracker> tracker_;

 private:
  std::mutex m_;
  std::map<std::string, fdds::Topic*> topics_;
};

class FastWriter final : public WriterImpl, public fdds::DataWriterListener {
 public:
  FastWriter(FastParticipant& p, const TopicKey& key, std::string_view profile,
             const EndpointOptions& options)
      : p_(p), waitable_(p.shutdown_) {
    auto* t = p.topic(key);
    const std::string prof(profile);
    fdds::DataWriterQos qos;
    if (p.publisher_->get_datawriter_qos_from_profile(prof, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("DDS data_writer profile '" + prof + "' not found");
    }
    if (options.deadline.count() > 0) qos.deadline().period = to_duration(options.deadline);
    // XCDR1 on both vendors: what fastcdr 1.0 and Cyclone's XCDR1 writers speak.
    qos.representation().m_value = {fdds::XCDR_DATA_REPRESENTATION};
    writer_ = p.publisher_->create_datawriter(
        t, qos, this,
        fdds::StatusMask::publication_matched() << fdds::StatusMask::offered_deadline_missed());
    if (writer_ == nullptr) {
      throw DdsError("cannot create a DDS writer on '" + std::string(key.topic) +
                     "' with profile '" + prof + "' (inconsistent QoS?)");
    }
    p.add(&waitable_);
  }
  ~FastWriter() override {
    p_.remove(&waitable_);
    p_.publisher_->delete_datawriter(writer_);
  }

  bool write(const void* sample) override { return writer_->write(const_cast<void*>(sample)); }
  std::size_t matched() const override { return matched_; }
  WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout, [&] { return matched_ >= n; });
  }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return writer_->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
  }
  std::uint64_t deadline_missed() const override { return deadline_missed_; }

  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched_ = static_cast<std::size_t>(std::max(0, s.current_count));
    waitable_.notify();
  }
  void on_offered_deadline_missed(fdds::DataWriter*,
                                  const fdds::OfferedDeadlineMissedStatus& s) override {
    deadline_missed_ = static_cast<std::uint64_t>(s.total_count);
  }

  FastParticipant& p_;
  Waitable waitable_;
  fdds::DataWriter* writer_ = nullptr;
  std::atomic<std::size_t> matched_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
};

class FastReader final : public ReaderImpl, public fdds::DataReaderListener {
 public:
  FastReader(FastParticipant& p, const TopicKey& key, std::string_view profile,
             std::function<void(ReaderImpl&)> on_data, const EndpointOptions& options)
      : p_(p), waitable_(p.shutdown_), on_data_(std::move(on_data)) {
    auto* t = p.topic(key);
    const std::string prof(profile);
    fdds::DataReaderQos qos;
    if (p.subscriber_->get_datareader_qos_from_profile(prof, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("DDS data_reader profile '" + prof + "' not found");
    }
    if (options.deadline.count() > 0) qos.deadline().period = to_duration(options.deadline);
    qos.type_consistency().representation.m_value = {fdds::XCDR_DATA_REPRESENTATION};
    const auto mask = fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched()
                                                         << fdds::StatusMask::sample_lost()
                                                         << fdds::StatusMask::requested_deadline_missed();
    fdds::DataReader* r = p.subscriber_->create_datareader(t, qos, this, mask);
    if (r == nullptr) {
      throw DdsError("cannot create a DDS reader on '" + std::string(key.topic) +
                     "' with profile '" + prof + "' (inconsistent QoS?)");
    }
    reader_.store(r);
    p.add(&waitable_);
  }
  ~FastReader() override {
    p_.remove(&waitable_);
    p_.subscriber_->delete_datareader(reader());
  }

  bool take_next(void* sample) override {
    while (reader()->take_next_sample(sample, &info_) == ReturnCode_t::RETCODE_OK) {
      if (info_.valid_data) return true;  // skip dispose/unregister notifications
    }
    return false;
  }
  bool take_next(void* sample, SampleMeta& meta) override {
    if (!take_next(sample)) return false;
    const auto& id = info_.sample_identity;
    meta.writer = to_guid(id.writer_guid());
    meta.sequence = id.sequence_number().to64long();
    meta.source_ns = info_.source_timestamp.to_ns();
    meta.reception_ns = info_.reception_timestamp.to_ns();
    return true;
  }
  std::uint64_t unread() override { return reader()->get_unread_count(); }
  WaitResult wait_data(std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout,
                    [&] { return reader()->get_unread_count() > 0; });
  }
  std::size_t matched() const override { return matched_; }
  WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) override {
    return wait_for(waitable_, p_.shutdown_, timeout, [&] { return matched_ >= n; });
  }
  std::uint64_t lost() const override { return lost_; }
  std::uint64_t deadline_missed() const override { return deadline_missed_; }

  void on_data_available(fdds::DataReader* r) override {
    // A sample can arrive before create_datareader has returned: take through the listener's
    // own reader then. (Dispatching the samples of that window from the constructor instead
    // deadlocked: it took dispatch_m_ and then the reader's lock, this callback runs under the
    // reader's lock and then takes dispatch_m_.)
    fdds::DataReader* none = nullptr;
    reader_.compare_exchange_strong(none, r);
    if (on_data_) dispatch();
    waitable_.notify();
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_ = static_cast<std::size_t>(std::max(0, s.current_count));
    waitable_.notify();
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    lost_ = static_cast<std::uint64_t>(std::max(0, s.total_count));
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const eprosima::fastrtps::RequestedDeadlineMissedStatus& s) override {
    deadline_missed_ = static_cast<std::uint64_t>(s.total_count);
  }

  FastParticipant& p_;
  Waitable waitable_;
  void dispatch() {
    std::lock_guard lk(dispatch_m_);
    on_data_(*this);
  }
  std::function<void(ReaderImpl&)> on_data_;
  std::mutex dispatch_m_;
  std::atomic<fdds::DataReader*> reader_{nullptr};
  fdds::DataReader* reader() const { return reader_.load(); }
  std::atomic<std::size_t> matched_{0};
  std::atomic<std::uint64_t> lost_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
  fdds::SampleInfo info_;
};

WriterImpl* FastParticipant::make_writer(const TopicKey& key, std::string_view profile,
                                         const EndpointOptions& options) {
  return new FastWriter(*this, key, profile, options);
}
ReaderImpl* FastParticipant::make_reader(const TopicKey& key, std::string_view profile,
                                         std::function<void(ReaderImpl&)> on_data,
                                         const EndpointOptions& options) {
  return new FastReader(*this, key, profile, std::move(on_data), options);
}

std::unique_ptr<ParticipantImpl> make_fastdds_participant(const Participant::Options& o) {
  return std::make_unique<FastParticipant>(o);
}

namespace {
// One TopicDataType per message type, for (de)serialisation outside a reader or writer.
fdds::TopicDataType* cached_type(TypeFactory f) {
  static std::mutex m;
  static std::map<TypeFactory, std::unique_ptr<fdds::TopicDataType>> cache;
  std::lock_guard lk(m);
  auto& t = cache[f];
  if (!t) t.reset(static_cast<fdds::TopicDataType*>(f()));
  return t.get();
}
}  // namespace

bool serialize(TypeFactory type, const void* sample, std::vector<std::uint8_t>& out) {
  fdds::TopicDataType* t = cached_type(type);
  void* s = const_cast<void*>(sample);  // the Fast DDS API takes void*; it does not modify it
  eprosima::fastrtps::rtps::SerializedPayload_t payload(t->getSerializedSizeProvider(s)());
  if (!t->serialize(s, &payload)) return false;
  out.assign(payload.data, payload.data + payload.length);
  return true;
}

bool deserialize(TypeFactory type, const std::uint8_t* data, std::size_t size, void* sample) {
  if (size < 4 || size > (1u << 24)) return false;
  fdds::TopicDataType* t = cached_type(type);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::copy(data, data + size, payload.data);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return t->deserialize(&payload, sample);
  } catch (const std::exception&) {  // Fast CDR throws NotEnoughMemoryException on short data
    return false;
  }
}

namespace {
std::chrono::nanoseconds to_ns(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return std::chrono::nanoseconds(0);
  return std::chrono::seconds(d.seconds) + std::chrono::nanoseconds(d.nanosec);
}
}  // namespace

EndpointQos read_endpoint_qos(const std::filesystem::path& file, std::string_view profile,
                              bool writer) {
  load_profiles_once(file);
  namespace xml = eprosima::fastrtps::xmlparser;
  const std::string prof(profile);
  EndpointQos q;
  auto fill = [&](const auto& topic, const auto& qos) {
    q.reliable = qos.m_reliability.kind == eprosima::fastrtps::RELIABLE_RELIABILITY_QOS;
    q.max_blocking = to_ns(qos.m_reliability.max_blocking_time);
    q.transient_local = qos.m_durability.kind != eprosima::fastrtps::VOLATILE_DURABILITY_QOS;
    q.keep_all = topic.historyQos.kind == eprosima::fastrtps::KEEP_ALL_HISTORY_QOS;
    q.depth = topic.historyQos.depth;
    const auto& rl = topic.resourceLimitsQos;
    auto limit = [](std::int32_t v) { return v <= 0 ? -1 : static_cast<int>(v); };
    q.max_samples = limit(rl.max_samples);
    q.max_instances = limit(rl.max_instances);
    q.max_samples_per_instance = limit(rl.max_samples_per_instance);
    q.deadline = to_ns(qos.m_deadline.period);
  };
  if (writer) {
    eprosima::fastrtps::PublisherAttributes a;
    if (xml::XMLProfileManager::fillPublisherAttributes(prof, a, false) != xml::XMLP_ret::XML_OK) {
      throw DdsError("DDS data_writer profile '" + prof + "' not found in '" + file.string() + "'");
    }
    fill(a.topic, a.qos);
  } else {
    eprosima::fastrtps::SubscriberAttributes a;
    if (xml::XMLProfileManager::fillSubscriberAttributes(prof, a, false) != xml::XMLP_ret::XML_OK) {
      throw DdsError("DDS data_reader profile '" + prof + "' not found in '" + file.string() + "'");
    }
    fill(a.topic, a.qos);
  }
  return q;
}

}  // namespace detail

}  // namespace uvms::dds
