// The vendor-neutral entry points of the dds/ layer: Participant picks its backend by vendor,
// and the typed Writer<T> / Reader<T> call the backend's endpoints through these functions.

#include <string>

#include "dds/backend.hpp"

namespace uvms::dds {
namespace detail {

WriterImpl* make_writer(Participant& p, const TopicKey& key, std::string_view profile,
                        const EndpointOptions& options) {
  return p.impl().make_writer(key, profile, options);
}
void destroy(WriterImpl* w) { delete w; }
bool write(WriterImpl& w, const void* sample) { return w.write(sample); }
std::size_t matched(const WriterImpl& w) { return w.matched(); }
WaitResult wait_matched(WriterImpl& w, std::size_t n, std::chrono::nanoseconds timeout) {
  return w.wait_matched(n, timeout);
}
bool wait_acknowledged(WriterImpl& w, std::chrono::nanoseconds timeout) {
  return w.wait_acknowledged(timeout);
}
std::uint64_t deadline_missed(const WriterImpl& w) { return w.deadline_missed(); }

ReaderImpl* make_reader(Participant& p, const TopicKey& key, std::string_view profile,
                        std::function<void(ReaderImpl&)> on_data, const EndpointOptions& options) {
  return p.impl().make_reader(key, profile, std::move(on_data), options);
}
void destroy(ReaderImpl* r) { delete r; }
bool take_next(ReaderImpl& r, void* sample) { return r.take_next(sample); }
bool take_next(ReaderImpl& r, void* sample, SampleMeta& meta) { return r.take_next(sample, meta); }
std::uint64_t unread(ReaderImpl& r) { return r.unread(); }
WaitResult wait_data(ReaderImpl& r, std::chrono::nanoseconds timeout) {
  return r.wait_data(timeout);
}
std::size_t matched(const ReaderImpl& r) { return r.matched(); }
WaitResult wait_matched(ReaderImpl& r, std::size_t n, std::chrono::nanoseconds timeout) {
  return r.wait_matched(n, timeout);
}
std::uint64_t lost(const ReaderImpl& r) { return r.lost(); }
std::uint64_t deadline_missed(const ReaderImpl& r) { return r.deadline_missed(); }

namespace {
std::unique_ptr<ParticipantImpl> make_participant(const Participant::Options& o) {
  if (o.domain < 0 || o.domain > 232) {
    throw DdsError("DDS domain " + std::to_string(o.domain) + " is out of range [0, 232]");
  }
  return o.vendor == Vendor::kCyclonedds ? make_cyclonedds_participant(o)
                                         : make_fastdds_participant(o);
}
}  // namespace

}  // namespace detail

Participant::Participant(const Options& options) : impl_(detail::make_participant(options)) {}
Participant::~Participant() = default;
void Participant::shutdown() { impl_->shutdown(); }
bool Participant::is_shutdown() const { return impl_->shutdown_; }
int Participant::domain() const { return impl_->options_.domain; }
const Participant::Options& Participant::options() const { return impl_->options_; }
std::vector<Participant::DiscoveredTopic> Participant::discovered_topics() const {
  return impl_->discovered_topics();
}
std::optional<std::string> Participant::peer_user_data(const Guid& endpoint) const {
  return impl_->peer_user_data(endpoint);
}

}  // namespace uvms::dds
