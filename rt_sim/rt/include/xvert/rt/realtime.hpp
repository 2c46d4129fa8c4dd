// Turning the calling thread into a real-time thread: memory locking, stack
// prefaulting, CPU pinning and SCHED_FIFO, each asked for, each reported.
//
// Call EnterRealtime() once, from the thread that is to become real-time,
// during start-up (it allocates the note string and makes system calls; it
// is not itself real-time safe). It never throws and never aborts: whatever
// the system refuses is left as it was (SCHED_OTHER, unpinned, unlocked), and
// the grant says what was refused and why, so the caller can log it and put
// it in the run report rather than silently measuring a non-real-time loop.
//
// Scope: SCHED_FIFO and affinity apply to the calling thread only;
// mlockall(MCL_CURRENT | MCL_FUTURE) applies to the whole process and stays in
// force (it is not undone by ReturnToNormal). Under MCL_FUTURE every later
// mapping is populated and locked on creation, including the full stack of
// every thread created afterwards (8 MiB each by default): create threads
// with modest stacks, or before EnterRealtime.
#pragma once

#include <sched.h>

#include <cstddef>
#include <string>

namespace xvert::rt {

struct RealtimeRequest {
  int priority = 80;                            // SCHED_FIFO priority, 1..99 on Linux
  int cpu = -1;                                 // CPU to pin to; -1 leaves affinity as is
  bool lock_memory = true;                      // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_bytes = 512 * 1024;  // stack to touch now; 0 for none
};

// Holds a PM QoS CPU wake-up latency request (/dev/cpu_dma_latency) for
// its lifetime, as cyclictest does by default: with it the idle CPUs stay in
// shallow states (on a virtual machine they poll instead of halting the
// vCPU), which removes tens of microseconds from every timer wake-up. The
// request ends when the file is closed, here in the destructor.
class CpuLatencyRequest {
 public:
  // max_latency_us >= 0; a negative value makes no request.
  explicit CpuLatencyRequest(int max_latency_us);
  ~CpuLatencyRequest();
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;
  bool active() const { return fd_ >= 0; }
  int latency_us() const { return latency_us_; }
  const std::string& note() const { return note_; }  // one line when refused

 private:
  int fd_ = -1;
  int latency_us_ = -1;
  std::string note_;
};

struct RealtimeGrant {
  bool fifo = false;           // the thread runs SCHED_FIFO
  bool memory_locked = false;  // mlockall succeeded
  bool pinned = false;         // affinity set to exactly `cpu`
  int priority = 0;            // SCHED_FIFO priority in force (0 under SCHED_OTHER)
  int cpu = -1;                // the CPU pinned to, -1 if not pinned
  std::string note;            // one line saying what was refused and why; empty if all granted
  bool realtime() const { return fifo && memory_locked; }
};

// See the file comment. A priority outside the SCHED_FIFO range is clamped
// into it (and said so in the note); a CPU that does not exist or is outside
// the process's allowed set is refused. If prefault_stack_bytes is more than
// the thread's stack can hold (less a 64 KiB margin) it is reduced to that
// (and said so).
RealtimeGrant EnterRealtime(const RealtimeRequest& request);

// Puts the calling thread back to SCHED_OTHER, nice value unchanged. Leaves
// affinity and the process-wide memory lock alone. Returns false if the
// kernel refused (it does not, for lowering a thread's own policy).
bool ReturnToNormal();

// For a scope, the calling thread runs SCHED_FIFO at `priority` (<= 0: left
// as it is); its policy and priority come back on leaving. The threads it
// creates meanwhile inherit the policy (pthread_create's default, inherit
// scheduling), which is how threads made by a library with no say in its
// threads' scheduling (Fast DDS 2.9's receive, event and data-sharing
// threads) are given a real-time priority: create its objects inside the
// scope. granted() is false when the kernel refused (no CAP_SYS_NICE, or an
// RLIMIT_RTPRIO below the priority): the threads are then as they were.
class ScopedFifo {
 public:
  explicit ScopedFifo(int priority);
  ~ScopedFifo();
  ScopedFifo(const ScopedFifo&) = delete;
  ScopedFifo& operator=(const ScopedFifo&) = delete;
  bool granted() const { return granted_; }

 private:
  bool granted_ = false;
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
};

}  // namespace xvert::rt
