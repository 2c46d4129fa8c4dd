// The real-time thread's body: the caller's original CPU mask back
// (thread_placement.hpp), then SCHED_FIFO, the CPU and locked memory of
// NodeOptions::realtime (what was granted into *grant and the loop's
// statistics), then RtLoop::Step until the run is complete or *stop (a
// signal) becomes true. SIL and HITL are paced by an absolute-deadline
// timer at the loop period (clock_paced); lockstep never is: it steps as
// soon as each command is in.
#pragma once

#include <sched.h>

#include <atomic>

#include "node.hpp"

namespace xvert::sim::node {

void RunLoopThread(RtLoop& loop, const NodeOptions& o, const cpu_set_t& original_mask,
                   const std::atomic<bool>* stop, rt::RealtimeGrant* grant);

}  // namespace xvert::sim::node
