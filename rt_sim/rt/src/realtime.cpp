#include "xvert/rt/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>

namespace xvert::rt {

namespace {

constexpr std::size_t kPageBytes = 4096;
constexpr std::size_t kStackMarginBytes = 64 * 1024;  // left untouched below the prefault buffer

std::string ErrnoText(int err) {
  char buf[128];
  // GNU strerror_r returns the message pointer (maybe not buf).
  return std::string(strerror_r(err, buf, sizeof buf)) + " (errno " + std::to_string(err) + ")";
}

void AppendNote(std::string* note, const std::string& part) {
  if (!note->empty()) *note += "; ";
  *note += part;
}

std::string RlimitText(int resource) {
  rlimit rl{};
  if (getrlimit(resource, &rl) != 0) return "unknown";
  if (rl.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(static_cast<unsigned long long>(rl.rlim_cur));
}

// Usable stack of the calling thread in bytes, 0 if unknown.
std::size_t ThreadStackBytes() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* addr = nullptr;
  std::size_t size = 0;
  const int rc = pthread_attr_getstack(&attr, &addr, &size);
  pthread_attr_destroy(&attr);
  return rc == 0 ? size : 0;
}

// Touches `bytes` of stack below the caller's frame, one write per page, so
// that those pages are present (and, under mlockall, locked) before the
// real-time loop needs them. noinline so the buffer really is a new frame.
[[gnu::noinline]] void PrefaultStack(std::size_t bytes) {
  auto* buf = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += kPageBytes) buf[i] = 0;
  if (bytes > 0) buf[bytes - 1] = 0;
  asm volatile("" : : "r"(buf) : "memory");  // keep the writes
}

}  // namespace

RealtimeGrant EnterRealtime(const RealtimeRequest& request) {
  RealtimeGrant grant;

  // 1. Memory: lock what is mapped now and everything mapped later.
  if (request.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      grant.memory_locked = true;
      // Heap pages, once faulted in and locked, stay: no trimming of the
      // heap's top and no mmap'd chunks (each one a fresh set of page faults
      // when allocated, and returned on free). A later allocation on a
      // non-real-time thread then reuses locked pages, and the resident size
      // stays flat over a soak instead of breathing by megabytes.
      mallopt(M_TRIM_THRESHOLD, -1);
      mallopt(M_MMAP_MAX, 0);
    } else {
      const int err = errno;
      AppendNote(&grant.note, "mlockall refused: " + ErrnoText(err) + ", RLIMIT_MEMLOCK " + RlimitText(RLIMIT_MEMLOCK) +
                                  " bytes (needs root, CAP_IPC_LOCK or a larger memlock limit)");
    }
  }

  // 2. Stack: fault in the pages the loop will use.
  if (request.prefault_stack_bytes > 0) {
    std::size_t bytes = request.prefault_stack_bytes;
    const std::size_t stack = ThreadStackBytes();
    if (stack == 0) {
      // Unknown stack size: touching blindly could run off the end of it.
      AppendNote(&grant.note, "stack prefault skipped: thread stack size unknown");
      bytes = 0;
    } else if (bytes + kStackMarginBytes > stack) {
      const std::size_t reduced = stack > kStackMarginBytes ? stack - kStackMarginBytes : 0;
      AppendNote(&grant.note, "stack prefault reduced from " + std::to_string(bytes) + " to " + std::to_string(reduced) +
                                  " bytes: thread stack is " + std::to_string(stack) + " bytes");
      bytes = reduced;
    }
    if (bytes > 0) PrefaultStack(bytes);
  }

  // 3. Affinity: exactly one CPU, if asked.
  if (request.cpu >= 0) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    const bool have_allowed = sched_getaffinity(0, sizeof allowed, &allowed) == 0;
    if (request.cpu >= CPU_SETSIZE) {
      AppendNote(&grant.note, "pinning to CPU " + std::to_string(request.cpu) + " refused: beyond CPU_SETSIZE " +
                                  std::to_string(CPU_SETSIZE));
    } else if (have_allowed && !CPU_ISSET(request.cpu, &allowed)) {
      AppendNote(&grant.note, "pinning to CPU " + std::to_string(request.cpu) +
                                  " refused: not in this process's allowed CPUs (" + std::to_string(CPU_COUNT(&allowed)) +
                                  " allowed, " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " online)");
    } else {
      cpu_set_t one;
      CPU_ZERO(&one);
      CPU_SET(request.cpu, &one);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof one, &one);
      if (rc == 0) {
        grant.pinned = true;
        grant.cpu = request.cpu;
      } else {
        AppendNote(&grant.note, "pinning to CPU " + std::to_string(request.cpu) + " refused: " + ErrnoText(rc));
      }
    }
  }

  // 4. Scheduling: SCHED_FIFO at the requested priority, clamped to range.
  const int prio_min = sched_get_priority_min(SCHED_FIFO);
  const int prio_max = sched_get_priority_max(SCHED_FIFO);
  int priority = request.priority;
  if (priority < prio_min || priority > prio_max) {
    const int clamped = priority < prio_min ? prio_min : prio_max;
    AppendNote(&grant.note, "SCHED_FIFO priority " + std::to_string(priority) + " clamped to " + std::to_string(clamped) +
                                " (range " + std::to_string(prio_min) + ".." + std::to_string(prio_max) + ")");
    priority = clamped;
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc != 0) {
    AppendNote(&grant.note, "SCHED_FIFO priority " + std::to_string(priority) + " refused: " + ErrnoText(rc) +
                                ", RLIMIT_RTPRIO " + RlimitText(RLIMIT_RTPRIO) +
                                " (needs root, CAP_SYS_NICE or rtprio limit); thread stays SCHED_OTHER");
  }
  // Timer slack: the kernel may defer an hrtimer wake-up by the thread's
  // slack (50 us by default) to batch wake-ups. Not every kernel drops it for
  // real-time threads, so ask for the minimum (1 ns; 0 would mean "default").
  if (prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) != 0) {
    AppendNote(&grant.note, "timer slack unchanged: " + ErrnoText(errno));
  }
  // Report what is in force, not what was asked.
  int policy = SCHED_OTHER;
  sched_param now{};
  if (pthread_getschedparam(pthread_self(), &policy, &now) == 0 && policy == SCHED_FIFO) {
    grant.fifo = true;
    grant.priority = now.sched_priority;
  }
  return grant;
}

bool ReturnToNormal() {
  sched_param param{};
  param.sched_priority = 0;
  return pthread_setschedparam(pthread_self(), SCHED_OTHER, &param) == 0;
}

ScopedFifo::ScopedFifo(int priority) {
  if (priority <= 0) return;
  if (pthread_getschedparam(pthread_self(), &old_policy_, &old_param_) != 0) return;
  sched_param p{};
  p.sched_priority = std::clamp(priority, sched_get_priority_min(SCHED_FIFO), sched_get_priority_max(SCHED_FIFO));
  granted_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

ScopedFifo::~ScopedFifo() {
  if (granted_) (void)pthread_setschedparam(pthread_self(), old_policy_, &old_param_);
}

CpuLatencyRequest::CpuLatencyRequest(int max_latency_us) {
  if (max_latency_us < 0) return;
  fd_ = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) {
    note_ = "cpu_dma_latency request refused: /dev/cpu_dma_latency: " + ErrnoText(errno);
    return;
  }
  const std::int32_t value = max_latency_us;
  if (write(fd_, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    note_ = "cpu_dma_latency request refused: write: " + ErrnoText(errno);
    close(fd_);
    fd_ = -1;
    return;
  }
  latency_us_ = max_latency_us;
}

CpuLatencyRequest::~CpuLatencyRequest() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace xvert::rt
