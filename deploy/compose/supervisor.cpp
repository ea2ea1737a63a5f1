#include "deploy/compose/supervisor.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace uvms::compose {

namespace {
bool executable(const std::filesystem::path& p) {
  return std::filesystem::is_regular_file(p) && ::access(p.c_str(), X_OK) == 0;
}

int open_log(const std::filesystem::path& log) {
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open log '" + log.string() + "': " + std::strerror(errno));
  return fd;
}

// In a forked child, before exec (async-signal-safe calls only): its own process group, dies
// with uvms-compose (parent-death signal; gone already if the parent changed).
void detach_child(pid_t parent) {
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(127);
}

// In a forked child, just before exec: stdout/stderr to log_fd (kept if < 0), stdin from
// /dev/null, no blocked signals (uvms-compose blocks SIGINT/SIGTERM in all its threads).
void child_io_and_signals(int log_fd) {
  if (log_fd >= 0) {
    ::dup2(log_fd, 1);
    ::dup2(log_fd, 2);
  }
  const int null_fd = ::open("/dev/null", O_RDONLY);
  if (null_fd >= 0) ::dup2(null_fd, 0);
  // Nothing else of uvms-compose's: its DDS sockets held open by a child would outlive it
  // (and a child's copy of a socket may take the datagrams meant for uvms-compose).
  ::close_range(3, ~0U, 0);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
}
// In a forked child, before exec: the scheduling policy, inherited by every thread the node
// creates (Fast DDS 2.9 has no per-thread settings). A refusal is one line in the log; the
// node runs on (and reports the policy it got in its metrics).
void apply_sched(const config::ResolvedSched& r, int log_fd) {
  using config::SchedPolicy;
  sched_param sp{};
  int policy = SCHED_OTHER;
  switch (r.policy) {
    case SchedPolicy::kFifo: policy = SCHED_FIFO; sp.sched_priority = r.priority; break;
    case SchedPolicy::kRr: policy = SCHED_RR; sp.sched_priority = r.priority; break;
    case SchedPolicy::kBatch: policy = SCHED_BATCH; break;
    case SchedPolicy::kIdle: policy = SCHED_IDLE; break;
    case SchedPolicy::kAuto:
    case SchedPolicy::kOther: policy = SCHED_OTHER; break;
  }
  if (policy != SCHED_OTHER && ::sched_setscheduler(0, policy, &sp) != 0) {
    const char msg[] = "uvms-compose: warning: scheduling policy refused; running on other\n";
    (void)!::write(log_fd, msg, sizeof msg - 1);
  }
  if (r.nice != 0 && ::setpriority(PRIO_PROCESS, 0, r.nice) != 0) {
    const char msg[] = "uvms-compose: warning: nice value refused\n";
    (void)!::write(log_fd, msg, sizeof msg - 1);
  }
}
}  // namespace

int probe_realtime() {
  const pid_t pid = ::fork();
  if (pid < 0) return errno;
  if (pid == 0) {
    sched_param sp{};
    sp.sched_priority = 1;
    ::_exit(::sched_setscheduler(0, SCHED_FIFO, &sp) == 0 ? 0 : (errno & 0x7f));
  }
  int st = 0;
  if (::waitpid(pid, &st, 0) != pid || !WIFEXITED(st)) return EPERM;
  return WEXITSTATUS(st);
}

std::string local_time(const char* format) {
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, format, std::localtime(&now));
  return buf;
}

std::optional<std::filesystem::path> find_executable(const std::string& command) {
  if (command.find('/') != std::string::npos) {
    if (executable(command)) return std::filesystem::absolute(command);
    return std::nullopt;
  }
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec && executable(self.parent_path() / command)) return self.parent_path() / command;
  if (const char* path = std::getenv("PATH")) {
    std::string rest = path;
    std::size_t pos = 0;
    while (pos <= rest.size()) {
      const auto end = rest.find(':', pos);
      const std::string dir = rest.substr(pos, end == std::string::npos ? end : end - pos);
      if (!dir.empty() && executable(std::filesystem::path(dir) / command)) {
        return std::filesystem::path(dir) / command;
      }
      if (end == std::string::npos) break;
      pos = end + 1;
    }
  }
  return std::nullopt;
}

void spawn(Child& c, const std::vector<std::string>& extra_env) {
  std::vector<char*> argv;
  for (auto& a : c.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_store;
  for (char** e = environ; *e != nullptr; ++e) env_store.emplace_back(*e);
  for (const auto& e : extra_env) env_store.push_back(e);
  std::vector<char*> env;
  for (auto& e : env_store) env.push_back(e.data());
  env.push_back(nullptr);
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  for (int cpu : c.config.cpus) CPU_SET(cpu, &cpus);
  const pid_t parent = getpid();

  const int log_fd = open_log(c.log);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(log_fd);
    throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  }
  if (pid == 0) {  // child: only async-signal-safe calls until exec
    detach_child(parent);
    if (!c.config.cpus.empty() && ::sched_setaffinity(0, sizeof cpus, &cpus) != 0) {
      const char msg[] = "uvms-compose: cannot set CPU affinity\n";
      (void)!::write(log_fd, msg, sizeof msg - 1);
      ::_exit(126);
    }
    apply_sched(c.sched, log_fd);
    child_io_and_signals(log_fd);
    ::execve(argv[0], argv.data(), env.data());
    const char msg[] = "uvms-compose: exec failed\n";
    (void)!::write(2, msg, sizeof msg - 1);  // the log (child_io_and_signals)
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also from the parent: no race with an early signal
  ::close(log_fd);
  c.pid = pid;
  c.started = std::chrono::steady_clock::now();
  c.exit_code.reset();
  c.exit_signal.reset();
}

bool reap(Child& c) {
  if (c.pid <= 0) return false;
  int st = 0;
  const pid_t r = ::waitpid(c.pid, &st, WNOHANG);
  if (r != c.pid) return false;
  // Anything left in its process group (grandchildren) goes with it.
  ::kill(-c.pid, SIGKILL);
  c.pid = -1;
  if (WIFEXITED(st)) {
    c.exit_code = WEXITSTATUS(st);
  } else if (WIFSIGNALED(st)) {
    c.exit_signal = WTERMSIG(st);
    c.exit_code = 128 + WTERMSIG(st);
  }
  return true;
}

void stop_all(std::vector<Child>& children,
              const std::function<void(const std::string&)>& on_event,
              const std::function<bool(const Child&)>& only) {
  using clock = std::chrono::steady_clock;
  std::vector<clock::time_point> deadline(children.size());
  // Reverse start order: consumers stop before the producers they depend on.
  for (std::size_t k = children.size(); k-- > 0;) {
    auto& c = children[k];
    if (c.pid <= 0 || (only && !only(c))) continue;
    ::kill(-c.pid, SIGINT);
    deadline[k] = clock::now() + std::chrono::duration_cast<clock::duration>(
                                     std::chrono::duration<double>(c.config.stop_grace_s));
  }
  for (;;) {
    bool any = false;
    for (std::size_t k = 0; k < children.size(); ++k) {
      auto& c = children[k];
      if (c.pid <= 0 || (only && !only(c))) continue;
      if (reap(c)) continue;
      if (clock::now() >= deadline[k]) {
        on_event(c.config.name + " did not stop within " +
                 std::to_string(c.config.stop_grace_s) + " s: SIGKILL");
        ::kill(-c.pid, SIGKILL);
        int st = 0;
        ::waitpid(c.pid, &st, 0);
        c.pid = -1;
        c.exit_signal = SIGKILL;
        c.exit_code = 128 + SIGKILL;
        continue;
      }
      any = true;
    }
    if (!any) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace uvms::compose

namespace uvms::compose {

int run_tool(const std::vector<std::string>& args, const std::filesystem::path& log,
             const std::function<bool()>& stop_requested) {
  std::vector<std::string> store = args;
  std::vector<char*> argv;
  for (auto& a : store) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = log.empty() ? -1 : open_log(log);
  const pid_t parent = getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    if (log_fd >= 0) ::close(log_fd);
    throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  }
  if (pid == 0) {  // child: only async-signal-safe calls until exec
    detach_child(parent);
    child_io_and_signals(log_fd);
    ::execvp(argv[0], argv.data());
    const char msg[] = "uvms-compose: exec failed\n";
    (void)!::write(2, msg, sizeof msg - 1);
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  if (log_fd >= 0) ::close(log_fd);
  using clock = std::chrono::steady_clock;
  std::optional<clock::time_point> kill_at;
  for (;;) {
    int st = 0;
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) {
      ::kill(-pid, SIGKILL);  // leftovers of its process group
      if (WIFEXITED(st)) return WEXITSTATUS(st);
      return WIFSIGNALED(st) ? 128 + WTERMSIG(st) : 1;
    }
    if (!kill_at && stop_requested && stop_requested()) {
      ::kill(-pid, SIGINT);
      kill_at = clock::now() + std::chrono::seconds(10);
    }
    if (kill_at && clock::now() >= *kill_at) ::kill(-pid, SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace uvms::compose
