// The link threads' scheduling (ServerOptions::fifo_priority): the downlink
// thread (DDS's receive thread, on its first frame) and the uplink thread
// each call Enter() first. With a priority > 0 they run SCHED_FIFO at it, so
// that on a loaded machine a compiler or a neighbour does not sit between a
// frame and its downlink, or a reply and its command; no mlockall, 64 KiB of
// stack prefaulted. Refused (e.g. without CAP_SYS_NICE): they stay
// SCHED_OTHER, and the placement says so.
#pragma once

#include <string>

namespace xvert::hil {

struct LinkScheduling {
  int fifo_priority = 0;  // <= 0: SCHED_OTHER
  int cpu = -1;           // the CPU the server's threads are pinned to (-1: none)

  // Enters it on the calling thread. Returns the thread's placement, e.g.
  // "SCHED_FIFO 70, cpu 0", or "SCHED_OTHER (why)" when refused.
  std::string Enter() const;

  // The placement of both link threads, as the report names it: one when
  // they are the same, else "downlink X, uplink Y". An empty downlink (no
  // frame came) is the uplink's.
  static std::string Describe(const std::string& downlink, const std::string& uplink);
};

}  // namespace xvert::hil
