#include "thread_placement.hpp"

#include "xvert/rt/stop_signal.hpp"

namespace xvert::sim::node {

CallerMask::CallerMask() {
  CPU_ZERO(&mask_);
  pthread_getaffinity_np(pthread_self(), sizeof mask_, &mask_);
}

CallerMask::~CallerMask() { pthread_setaffinity_np(pthread_self(), sizeof mask_, &mask_); }

void EnterDdsThread(const NodeOptions& o) {
  if (o.dds_priority <= 0) {
    rt::PinCurrentThread(o.publisher_cpu);
    return;
  }
  rt::RealtimeRequest req;
  req.priority = o.dds_priority;
  req.cpu = o.publisher_cpu;
  req.lock_memory = false;
  req.prefault_stack_bytes = 64 * 1024;
  (void)rt::EnterRealtime(req);
}

}  // namespace xvert::sim::node
