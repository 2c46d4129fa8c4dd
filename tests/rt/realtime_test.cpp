#include "xvert/rt/realtime.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

namespace xvert::rt {
namespace {

// The highest CPU this process may run on (1 on the 2-vCPU rig).
int LastAllowedCpu() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 0;
  int last = 0;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) last = c;
  }
  return last;
}

struct Observed {
  RealtimeGrant grant;
  int policy = -1;
  int pthread_policy = -1;
  int priority = -1;
  int cpu_after = -1;
  bool returned = false;
  int policy_after_return = -1;
};

// Runs EnterRealtime on a fresh thread (so the test runner's own thread is
// not left SCHED_FIFO) and reports what the kernel says afterwards.
Observed EnterOnFreshThread(const RealtimeRequest& request) {
  Observed o;
  std::thread t([&] {
    o.grant = EnterRealtime(request);
    o.policy = sched_getscheduler(0);  // per thread on Linux
    sched_param p{};
    pthread_getschedparam(pthread_self(), &o.pthread_policy, &p);
    o.priority = p.sched_priority;
    o.cpu_after = sched_getcpu();
    o.returned = ReturnToNormal();
    o.policy_after_return = sched_getscheduler(0);
  });
  t.join();
  return o;
}

TEST(Realtime, RootGetsFifoAtThePriorityOnTheCpu) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for SCHED_FIFO and mlockall (euid " << geteuid() << ")";
  RealtimeRequest req;
  req.priority = 80;
  req.cpu = LastAllowedCpu();
  req.lock_memory = true;
  req.prefault_stack_bytes = 256 * 1024;
  const Observed o = EnterOnFreshThread(req);

  EXPECT_TRUE(o.grant.note.empty()) << o.grant.note;
  EXPECT_TRUE(o.grant.fifo);
  EXPECT_TRUE(o.grant.memory_locked);
  EXPECT_TRUE(o.grant.pinned);
  EXPECT_TRUE(o.grant.realtime());
  EXPECT_EQ(o.grant.priority, 80);
  EXPECT_EQ(o.grant.cpu, req.cpu);
  EXPECT_EQ(o.policy, SCHED_FIFO);
  EXPECT_EQ(o.pthread_policy, SCHED_FIFO);
  EXPECT_EQ(o.priority, 80);
  EXPECT_EQ(o.cpu_after, req.cpu);
  EXPECT_TRUE(o.returned);
  EXPECT_EQ(o.policy_after_return, SCHED_OTHER);
}

// ScopedFifo: inside the scope the thread is SCHED_FIFO and the threads it
// makes inherit it (how Fast DDS's threads get a priority); on leaving it
// is back to its policy; priority 0 leaves everything alone.
TEST(Realtime, ScopedFifoIsInheritedByThreadsMadeInsideAndUndoneAfter) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for SCHED_FIFO (euid " << geteuid() << ")";
  struct Seen {
    int inside = -1, inside_priority = -1, child = -1, child_priority = -1, after = -1, child_after = -1;
    bool granted = false, untouched_granted = true;
    int untouched = -1;
  } seen;
  auto policy_of_self = [](int* priority) {
    int policy = -1;
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy, &p);
    if (priority) *priority = p.sched_priority;
    return policy;
  };
  std::thread t([&] {
    {
      const ScopedFifo f(65);
      seen.granted = f.granted();
      seen.inside = policy_of_self(&seen.inside_priority);
      std::thread child([&] { seen.child = policy_of_self(&seen.child_priority); });
      child.join();
    }
    seen.after = policy_of_self(nullptr);
    std::thread later([&] { seen.child_after = policy_of_self(nullptr); });
    later.join();
    const ScopedFifo none(0);
    seen.untouched_granted = none.granted();
    seen.untouched = policy_of_self(nullptr);
  });
  t.join();
  EXPECT_TRUE(seen.granted);
  EXPECT_EQ(seen.inside, SCHED_FIFO);
  EXPECT_EQ(seen.inside_priority, 65);
  EXPECT_EQ(seen.child, SCHED_FIFO) << "a thread made inside the scope did not inherit SCHED_FIFO";
  EXPECT_EQ(seen.child_priority, 65);
  EXPECT_EQ(seen.after, SCHED_OTHER);
  EXPECT_EQ(seen.child_after, SCHED_OTHER);
  EXPECT_FALSE(seen.untouched_granted);
  EXPECT_EQ(seen.untouched, SCHED_OTHER);
}

TEST(Realtime, OutOfRangeRequestsAreClampedOrRefusedAndSaidSo) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for SCHED_FIFO (euid " << geteuid() << ")";
  RealtimeRequest req;
  req.priority = 150;  // above SCHED_FIFO's 99
  req.cpu = CPU_SETSIZE + 5;
  req.lock_memory = false;
  req.prefault_stack_bytes = std::size_t{1} << 40;  // far more than any stack
  const Observed o = EnterOnFreshThread(req);

  EXPECT_TRUE(o.grant.fifo);
  EXPECT_EQ(o.grant.priority, sched_get_priority_max(SCHED_FIFO));
  EXPECT_FALSE(o.grant.pinned);
  EXPECT_EQ(o.grant.cpu, -1);
  EXPECT_FALSE(o.grant.memory_locked);  // not asked
  EXPECT_FALSE(o.grant.realtime());
  EXPECT_NE(o.grant.note.find("clamped"), std::string::npos) << o.grant.note;
  EXPECT_NE(o.grant.note.find("pinning to CPU"), std::string::npos) << o.grant.note;
  EXPECT_NE(o.grant.note.find("stack prefault reduced"), std::string::npos) << o.grant.note;
  EXPECT_EQ(o.grant.note.find('\n'), std::string::npos) << "note must be one line";
}

// An unprivileged process is refused SCHED_FIFO and (with this process's
// mappings, above the default 8 MiB memlock limit) mlockall: EnterRealtime
// carries on as SCHED_OTHER and says why. As root the refusal is produced by
// dropping to "nobody" in a forked child; otherwise in this process.
TEST(Realtime, RefusalCarriesOnAndSaysWhy) {
  auto check = [](const RealtimeGrant& g) {
    return !g.fifo && !g.realtime() && g.priority == 0 && !g.note.empty() &&
           g.note.find("SCHED_FIFO priority 80 refused") != std::string::npos &&
           g.note.find('\n') == std::string::npos && sched_getscheduler(0) == SCHED_OTHER;
  };
  RealtimeRequest req;
  req.priority = 80;
  req.cpu = -1;
  if (geteuid() != 0) {
    rlimit rl{};
    if (getrlimit(RLIMIT_RTPRIO, &rl) == 0 && (rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur >= 80)) {
      GTEST_SKIP() << "RLIMIT_RTPRIO allows SCHED_FIFO 80 without root: no refusal to observe";
    }
    const RealtimeGrant g = EnterRealtime(req);
    EXPECT_TRUE(check(g)) << g.note;
    return;
  }
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (setgid(65534) != 0 || setuid(65534) != 0) _exit(3);
    const RealtimeGrant g = EnterRealtime(req);
    _exit(check(g) ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "child as uid 65534: 1 = grant not as expected, 3 = could not drop root";
}

}  // namespace
}  // namespace xvert::rt
