// The allocator thresholds of a node (node::fix_allocator_thresholds): large blocks freed by
// a long-running node go back to the system. The pattern is Cyclone's receive buffers: 1 MiB
// blocks taken in turn by one thread, each freed after the next is taken, with small
// allocations made in between that outlive them. Each case runs in a child process, so that
// glibc's thresholds start from their defaults.
#include "node/node.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace un = uvms::node;

namespace {
long rss_anon_kib() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "RssAnon:") {
      long kib = 0;
      f >> kib;
      return kib;
    }
    f.ignore(4096, '\n');
  }
  return -1;
}

// RssAnon kept, in KiB, after 16 turns of 1 MiB buffers have been freed.
long retained_after_buffer_turns() {
  constexpr std::size_t kBuffer = 1 << 20;
  long retained = 0;
  std::thread t([&] {  // a thread of its own, as a DDS receive thread, with its own arena
    std::vector<void*> pins;
    pins.reserve(64);
    void* warm = std::malloc(64);  // the thread's arena exists before the baseline
    const long before = rss_anon_kib();
    void* live = nullptr;
    for (int i = 0; i < 16; ++i) {
      void* b = std::malloc(kBuffer);
      std::memset(b, i + 1, kBuffer);  // filled, as a receive buffer is
      pins.push_back(std::malloc(64));
      std::free(live);
      live = b;
    }
    std::free(live);
    retained = rss_anon_kib() - before;
    for (void* p : pins) std::free(p);
    std::free(warm);
  });
  t.join();
  return retained;
}

// Runs the buffer turns in a child process, with or without the node's thresholds.
std::optional<long> retained_in_child(bool fixed) {
  int fd[2];
  if (::pipe(fd) != 0) return std::nullopt;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fd[0]);
    if (fixed) un::fix_allocator_thresholds();
    const long r = retained_after_buffer_turns();
    const ssize_t n = ::write(fd[1], &r, sizeof r);
    ::_exit(n == static_cast<ssize_t>(sizeof r) ? 0 : 1);
  }
  ::close(fd[1]);
  long r = 0;
  const bool got = ::read(fd[0], &r, sizeof r) == static_cast<ssize_t>(sizeof r);
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!got || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
  return r;
}
}  // namespace

TEST(Allocator, FreedReceiveBuffersGoBackToTheSystem) {
  const std::optional<long> fixed = retained_in_child(true);
  ASSERT_TRUE(fixed) << "the child failed";
  std::printf("RssAnon kept after 16 freed 1 MiB buffers: %ld KiB\n", *fixed);
  EXPECT_LT(*fixed, 256) << "KiB of freed 1 MiB buffers still resident with the node's thresholds";
}

TEST(Allocator, WithoutTheFixedThresholdsTheHeapKeepsThem) {
  // The control: glibc's rising threshold keeps the buffers in the heap, where they stay
  // resident after they are freed. If this changes, the fix is no longer needed.
  const std::optional<long> dynamic = retained_in_child(false);
  ASSERT_TRUE(dynamic) << "the child failed";
  std::printf("RssAnon kept after 16 freed 1 MiB buffers: %ld KiB\n", *dynamic);
  EXPECT_GE(*dynamic, 1024) << "KiB retained with glibc's default thresholds";
}
