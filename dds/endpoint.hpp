#pragma once
// Typed writers and readers over type-erased backend endpoints.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace uvms::dds {

/// What DDS says about one received sample (the recorder keeps it with the payload).
struct SampleMeta {
  Guid writer{};                          ///< writer GUID: 12-byte prefix + 4-byte entity id
  std::uint64_t sequence = 0;             ///< the writer's DDS sequence number (1, 2, ...)
  std::int64_t source_ns = 0;             ///< source timestamp (writer's clock, ns since 1970)
  std::int64_t reception_ns = 0;          ///< reception timestamp (reader's clock)
};

/// Settings of one endpoint that come from the scenario, not from its XML profile.
struct EndpointOptions {
  /// DEADLINE period (0: the profile's, infinite by default). A writer offers a sample per
  /// period, a reader requests one; a reader that requests a deadline matches only writers
  /// that offer one at least as short. Missed periods are counted (deadline_missed()).
  std::chrono::nanoseconds deadline{0};
};

namespace detail {

/// Creates the backend's type support object of one message type (opaque here).
using TypeFactory = void* (*)();
template <class T>
TypeFactory type_factory();  // defined for every IDL type in the backend

struct TopicKey {
  std::string_view topic;
  std::string_view type_name;
  TypeFactory factory;
};

class WriterImpl;
class ReaderImpl;

WriterImpl* make_writer(Participant& p, const TopicKey& key, std::string_view profile,
                        const EndpointOptions& options = {});
void destroy(WriterImpl* w);
bool write(WriterImpl& w, const void* sample);
std::size_t matched(const WriterImpl& w);
WaitResult wait_matched(WriterImpl& w, std::size_t n, std::chrono::nanoseconds timeout);
bool wait_acknowledged(WriterImpl& w, std::chrono::nanoseconds timeout);
std::uint64_t deadline_missed(const WriterImpl& w);

/// on_data (optional) runs on the backend's receive thread whenever samples arrive
/// (serialised: never twice at once).
ReaderImpl* make_reader(Participant& p, const TopicKey& key, std::string_view profile,
                        std::function<void(ReaderImpl&)> on_data = {},
                        const EndpointOptions& options = {});
void destroy(ReaderImpl* r);
bool take_next(ReaderImpl& r, void* sample);
bool take_next(ReaderImpl& r, void* sample, SampleMeta& meta);
/// The type's serialized form as on the wire (CDR with its 4-byte encapsulation header).
bool serialize(TypeFactory type, const void* sample, std::vector<std::uint8_t>& out);
bool deserialize(TypeFactory type, const std::uint8_t* data, std::size_t size, void* sample);
std::uint64_t unread(ReaderImpl& r);
WaitResult wait_data(ReaderImpl& r, std::chrono::nanoseconds timeout);
std::size_t matched(const ReaderImpl& r);
WaitResult wait_matched(ReaderImpl& r, std::size_t n, std::chrono::nanoseconds timeout);
std::uint64_t lost(const ReaderImpl& r);
std::uint64_t deadline_missed(const ReaderImpl& r);

struct WriterDeleter {
  void operator()(WriterImpl* w) const { destroy(w); }
};
struct ReaderDeleter {
  void operator()(ReaderImpl* r) const { destroy(r); }
};

template <class T>
TopicKey key_of(const TopicSpec<T>& spec) {
  return {spec.name, msg::TypeTraits<T>::kName, type_factory<T>()};
}

}  // namespace detail

/// Publishes samples of T on one topic. write() never throws and never allocates for
/// fixed-size types; a failed write is counted.
template <class T>
class Writer {
 public:
  /// profile: XML data_writer profile; empty = the topic's default.
  Writer(Participant& p, const TopicSpec<T>& spec, std::string_view profile = {},
         const EndpointOptions& options = {})
      : impl_(detail::make_writer(p, detail::key_of(spec),
                                  profile.empty() ? spec.writer_profile : profile, options)) {}

  /// Returns false if the backend refused the sample (counted in failed()).
  bool write(const T& sample) {
    if (detail::write(*impl_, &sample)) {
      ++written_;
      return true;
    }
    ++failed_;
    return false;
  }

  std::size_t matched_readers() const { return detail::matched(*impl_); }
  /// Waits (wall clock) until at least n readers are matched.
  WaitResult wait_for_readers(std::size_t n, std::chrono::nanoseconds timeout) {
    return detail::wait_matched(*impl_, n, timeout);
  }
  /// Blocks until every matched reliable reader acknowledged all samples, or timeout.
  bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) {
    return detail::wait_acknowledged(*impl_, timeout);
  }
  std::uint64_t written() const { return written_; }
  std::uint64_t failed() const { return failed_; }
  /// Periods of the offered DEADLINE without a write (EndpointOptions::deadline), total.
  std::uint64_t deadline_missed() const { return detail::deadline_missed(*impl_); }

 private:
  std::unique_ptr<detail::WriterImpl, detail::WriterDeleter> impl_;
  std::uint64_t written_ = 0;
  std::uint64_t failed_ = 0;
};

/// Decides at take time whether a received sample reaches the node (node/intake.hpp): false
/// drops it, and the gate counts why. Runs on the taking thread (the receive thread for
/// callback readers); must not block.
template <class T>
using Gate = std::function<bool(const T&, const SampleMeta&)>;

/// Receives samples of T on one topic. Takes never block; wait() blocks until data, a
/// timeout (wall clock) or the participant's shutdown.
///
/// Two reception paths: poll/wait from the node's own thread (take_next, take_latest, wait),
/// or a callback that runs on the DDS receive thread for every sample (the constructor with
/// on_sample). The callback saves a thread hand-off per sample (bench/README.md: about 10 %
/// of a loopback round trip); it may write to other topics but must not block, and a
/// callback reader must not also be taken from another thread.
template <class T>
class Reader {
 public:
  /// profile: XML data_reader profile; empty = the topic's control-loop default.
  /// gate: every sample passes it before any take returns it (none: all pass).
  Reader(Participant& p, const TopicSpec<T>& spec, std::string_view profile = {},
         const EndpointOptions& options = {}, Gate<T> gate = {})
      : gate_(std::move(gate)),
        impl_(detail::make_reader(p, detail::key_of(spec),
                                  profile.empty() ? spec.reader_profile : profile, {},
                                  options)) {}

  /// Callback reader: on_sample(const T&) runs on the receive thread for every valid sample.
  Reader(Participant& p, const TopicSpec<T>& spec, std::function<void(const T&)> on_sample,
         std::string_view profile = {}, const EndpointOptions& options = {}, Gate<T> gate = {})
      : gate_(std::move(gate)),
        on_sample_(std::move(on_sample)),
        impl_(detail::make_reader(p, detail::key_of(spec),
                                  profile.empty() ? spec.reader_profile : profile,
                                  [this](detail::ReaderImpl& r) {
                                    // r, not impl_: this can run before impl_ is set.
                                    while (take(r, callback_scratch_, gate_meta_)) {
                                      on_sample_(callback_scratch_);
                                    }
                                  },
                                  options)) {}

  /// Takes the oldest unread valid sample into out; false when there is none.
  bool take_next(T& out) {
    if (!gate_) return detail::take_next(*impl_, &out);
    return take(*impl_, out, gate_meta_);
  }
  /// The same, with the sample's DDS metadata (writer, sequence number, timestamps).
  bool take_next(T& out, SampleMeta& meta) {
    if (!gate_) return detail::take_next(*impl_, &out, meta);
    return take(*impl_, out, meta);
  }

  /// Drains the reader and keeps the newest valid sample in out; false if there was none
  /// (out untouched).
  bool take_latest(T& out) {
    if (!take_next(out)) return false;
    while (take_next(scratch_)) out = scratch_;
    return true;
  }

  /// Calls f(const T&) for every unread valid sample, oldest first; returns the count.
  template <class F>
  std::size_t take_all(F&& f) {
    std::size_t n = 0;
    while (take_next(scratch_)) {
      f(static_cast<const T&>(scratch_));
      ++n;
    }
    return n;
  }

  std::uint64_t unread() { return detail::unread(*impl_); }
  WaitResult wait(std::chrono::nanoseconds timeout) { return detail::wait_data(*impl_, timeout); }
  std::size_t matched_writers() const { return detail::matched(*impl_); }
  WaitResult wait_for_writers(std::size_t n, std::chrono::nanoseconds timeout) {
    return detail::wait_matched(*impl_, n, timeout);
  }
  /// Samples the backend reports lost (never delivered), total.
  std::uint64_t lost() const { return detail::lost(*impl_); }
  /// Periods of the requested DEADLINE without a sample (EndpointOptions::deadline), total.
  std::uint64_t deadline_missed() const { return detail::deadline_missed(*impl_); }

 private:
  // The next sample that passes the gate (all, without one). Through a scratch sample, so that
  // a refused one leaves `out` as it was.
  bool take(detail::ReaderImpl& r, T& out, SampleMeta& meta) {
    if (!gate_) return detail::take_next(r, &out);  // the callback path: no metadata needed
    while (detail::take_next(r, &gate_scratch_, meta)) {
      if (gate_(gate_scratch_, meta)) {
        out = gate_scratch_;
        return true;
      }
    }
    return false;
  }

  // Declared before impl_: the backend (and its callbacks) is gone before these are.
  Gate<T> gate_;
  T gate_scratch_{};
  SampleMeta gate_meta_{};
  std::function<void(const T&)> on_sample_;
  T callback_scratch_{};
  T scratch_{};
  std::unique_ptr<detail::ReaderImpl, detail::ReaderDeleter> impl_;
};

/// Serialized form of a sample (CDR as on the wire, with its encapsulation header); false if
/// the backend refused it. Allocates: not for the control loops.
template <class T>
bool serialize(const T& sample, std::vector<std::uint8_t>& out) {
  return detail::serialize(detail::type_factory<T>(), &sample, out);
}
/// The inverse of serialize(); false for bytes that are not a serialized T.
template <class T>
bool deserialize(const std::uint8_t* data, std::size_t size, T& out) {
  return detail::deserialize(detail::type_factory<T>(), data, size, &out);
}

}  // namespace uvms::dds
