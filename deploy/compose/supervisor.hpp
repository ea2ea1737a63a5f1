#pragma once
// Child-process supervision for uvms-compose: start in order, each in its own process group
// (pinned, logged), restart on failure, and stop every child (SIGINT, then SIGKILL after a
// grace period). No DDS here: readiness is asked of a callback.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "config/scenario.hpp"

namespace uvms::compose {

/// One supervised child.
struct Child {
  config::ProcessConfig config;
  std::filesystem::path executable;
  std::vector<std::string> argv;  ///< full argv, argv[0] = executable
  std::filesystem::path log;
  pid_t pid = -1;                 ///< -1 when not running
  int restarts = 0;
  bool finished = false;          ///< exited and will not be restarted
  std::optional<int> exit_code;   ///< last exit code (128 + signal for a signal)
  std::optional<int> exit_signal; ///< signal that ended it, if any
  std::chrono::steady_clock::time_point started{};
  config::ResolvedSched sched{};  ///< applied in the child before exec
};

/// 0 if children may be put on SCHED_FIFO here, else the errno of the refusal (EPERM without
/// root or CAP_SYS_NICE, or in a cgroup without a real-time budget). Probed in a forked child.
int probe_realtime();

/// The local time in strftime `format` (run folder names: "%Y%m%d-%H%M%S").
std::string local_time(const char* format);

/// Finds `command`: a path with '/' as is; otherwise next to uvms-compose, then on PATH.
/// Returns nullopt if not found or not executable.
std::optional<std::filesystem::path> find_executable(const std::string& command);

/// Starts the child (fork/exec, new process group, CPU affinity, scheduling policy, log,
/// parent-death signal).
/// extra_env: NAME=VALUE entries added to the environment. Throws std::runtime_error.
void spawn(Child& c, const std::vector<std::string>& extra_env);

/// Non-blocking reap: updates pid/exit_code/exit_signal of an exited child; true if it exited.
bool reap(Child& c);

/// Stops every running child: SIGINT to each process group, waits up to each child's
/// stop_grace_s, then SIGKILL. Returns when none is left. on_event reports what happened.
/// `only`, when given, limits the stop to the children it accepts.
void stop_all(std::vector<Child>& children, const std::function<void(const std::string&)>& on_event,
              const std::function<bool(const Child&)>& only = {});

}  // namespace uvms::compose

namespace uvms::compose {

/// Runs a tool to completion in its own process group (signals unblocked, stdin /dev/null,
/// stdout and stderr to `log`, or inherited when `log` is empty). While it runs, polls
/// `stop_requested` every 100 ms; once true, sends SIGINT to the tool (SIGKILL 10 s later).
/// Returns its exit code (128 + signal if killed). Throws std::runtime_error if it cannot start.
int run_tool(const std::vector<std::string>& argv, const std::filesystem::path& log,
             const std::function<bool()>& stop_requested);

}  // namespace uvms::compose
