#include "link_scheduling.hpp"

#include "xvert/rt/realtime.hpp"

namespace xvert::hil {

std::string LinkScheduling::Enter() const {
  if (fifo_priority <= 0) return std::string("SCHED_OTHER") + (cpu >= 0 ? ", cpu " + std::to_string(cpu) : "");
  rt::RealtimeRequest req;
  req.priority = fifo_priority;
  req.cpu = cpu;
  req.lock_memory = false;
  req.prefault_stack_bytes = 64 * 1024;
  const rt::RealtimeGrant g = rt::EnterRealtime(req);
  std::string p = g.fifo ? "SCHED_FIFO " + std::to_string(g.priority) : std::string("SCHED_OTHER");
  if (g.pinned) p += ", cpu " + std::to_string(g.cpu);
  if (!g.note.empty()) p += " (" + g.note + ")";
  return p;
}

std::string LinkScheduling::Describe(const std::string& downlink, const std::string& uplink) {
  const std::string& d = downlink.empty() ? uplink : downlink;  // no frame came
  return d == uplink ? d : "downlink " + d + ", uplink " + uplink;
}

}  // namespace xvert::hil
