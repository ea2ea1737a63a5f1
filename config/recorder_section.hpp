#pragma once
// `recorder:` the recording of a run (uvms-recorder, recorder/bag.hpp).

#include <string>

#include "config/schema.hpp"

namespace uvms::config {

struct RecorderSection {
  std::string file{};   ///< empty: $UVMS_RUN_DIR/run.db (set by uvms-compose), else ./run.db
  int flush_ms = 100;   ///< commit period: the most a crash can lose
  int quiet_ms = 300;   ///< after a stop request, keep draining until this long without samples
  bool plots = false;   ///< uvms-compose renders DIR/plots/ from run.db at the end of a run
  bool operator==(const RecorderSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, RecorderSection& s) {
  a.Field("file", s.file, {.help = "recording file; empty = RUN_DIR/run.db (uvms-compose), else ./run.db"});
  a.Field("flush_ms", s.flush_ms,
          {.unit = "ms", .min = 1, .max = 10000, .help = "commit period: the most samples a crash can lose"});
  a.Field("quiet_ms", s.quiet_ms,
          {.unit = "ms", .min = 0, .max = 60000, .help = "after a stop request, drain until this long without samples"});
  a.Field("plots", s.plots, {.help = "uvms-compose renders RUN_DIR/plots/ from run.db after the run"});
}

}  // namespace uvms::config
