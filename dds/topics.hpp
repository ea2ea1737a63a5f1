#pragma once
// The topic catalogue: every topic of DESIGN.md section 2 with its type and QoS profiles.

#include <array>
#include <string_view>

#include "uvms_fields.hpp"

namespace uvms::dds {

/// A topic of type T and the XML profiles its writers and readers use by default.
template <class T>
struct TopicSpec {
  using Type = T;
  std::string_view name;
  std::string_view writer_profile;
  std::string_view reader_profile;      ///< control-loop reader (newest sample matters)
  std::string_view reader_all_profile;  ///< reader that must see every sample
};

/// Untyped view of a topic, for tools that list or dispatch on topics.
struct TopicInfo {
  std::string_view name;
  std::string_view type_name;
  std::string_view writer_profile;
  std::string_view reader_profile;
  std::string_view reader_all_profile;
};

namespace topics {
inline constexpr TopicSpec<uvms::State> kState{"uvms/state", "stream_writer", "stream_reader",
                                               "stream_reader_all"};
inline constexpr TopicSpec<uvms::Command> kCommand{"uvms/command", "stream_writer",
                                                   "stream_reader", "stream_reader_all"};
inline constexpr TopicSpec<uvms::Estimate> kEstimate{"uvms/estimate", "stream_writer",
                                                     "stream_reader", "stream_reader_all"};
inline constexpr TopicSpec<uvms::Reference> kReference{"uvms/reference", "stream_writer",
                                                       "stream_reader", "stream_reader_all"};
inline constexpr TopicSpec<uvms::Truth> kTruth{"uvms/truth", "stream_writer", "stream_reader",
                                               "stream_reader_all"};
inline constexpr TopicSpec<uvms::Gains> kGains{"uvms/gains", "latched_writer", "latched_reader",
                                               "latched_reader_all"};
inline constexpr TopicSpec<uvms::Health> kHealth{"uvms/health", "latched_writer",
                                                 "latched_reader", "latched_reader_all"};
/// Host to host (uvms-compose only, not in for_each_topic: never recorded).
inline constexpr TopicSpec<uvms::Report> kReport{"uvms/report", "latched_writer",
                                                 "latched_reader", "latched_reader_all"};
}  // namespace topics

template <class T>
constexpr TopicInfo info(const TopicSpec<T>& s) {
  return {s.name, msg::TypeTraits<T>::kName, s.writer_profile, s.reader_profile,
          s.reader_all_profile};
}

/// Calls f(spec) for every topic of the catalogue, in a fixed order.
template <class F>
void for_each_topic(F&& f) {
  f(topics::kState);
  f(topics::kCommand);
  f(topics::kEstimate);
  f(topics::kReference);
  f(topics::kGains);
  f(topics::kTruth);
  f(topics::kHealth);
}

}  // namespace uvms::dds
