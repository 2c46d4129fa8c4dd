// Where the node's threads run. The calling thread moves to the DDS CPU
// first, so that every thread created from then on (Fast DDS's own receive,
// event and discovery threads included) inherits it and keeps off the
// loop's CPU; the loop thread gets the caller's original mask back, then
// pins itself (loop_thread.hpp).
//
// The threads that hand samples between the loop and DDS (publisher,
// command intake, responder) run where and as Fast DDS's own do: pinned to
// the DDS CPU, SCHED_FIFO at NodeOptions::dds_priority when it is set, so
// that a frame goes out and a command comes in on time on a busy machine.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <thread>

#include "node.hpp"

namespace xvert::sim::node {

// The caller's CPU mask, taken at construction; the caller gets it back on
// destruction, on every return.
class CallerMask {
 public:
  CallerMask();
  ~CallerMask();
  CallerMask(const CallerMask&) = delete;
  CallerMask& operator=(const CallerMask&) = delete;
  const cpu_set_t& mask() const { return mask_; }

 private:
  cpu_set_t mask_;
};

// The first call of each DDS-side thread: pinned to o.publisher_cpu, and
// SCHED_FIFO at o.dds_priority when it is above 0.
void EnterDdsThread(const NodeOptions& o);

// A new DDS-side thread that enters as EnterDdsThread says, then runs body.
template <class F>
std::thread StartDdsThread(const NodeOptions& o, F body) {
  return std::thread([&o, body] {
    EnterDdsThread(o);
    body();
  });
}

}  // namespace xvert::sim::node
