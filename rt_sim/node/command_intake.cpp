#include "command_intake.hpp"

#include <chrono>

#include "command_writer_gate.hpp"
#include "dds_bridge.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

namespace {

// The pinned server counts as dead, and another server-role writer may take
// its place, after this many periods without a command from it.
constexpr std::int64_t kPinnedServerSilentPeriods = 4;

}  // namespace

void CommandIntake::Run() {
  msg::ActuatorCommand c;
  dds::SampleMeta meta;
  CommandWriterGate gate(dds_.participant(), o_.responder, kPinnedServerSilentPeriods * loop_.period_ns());
  while (!stop_.load(std::memory_order_acquire)) {
    if (!dds_.commands().WaitTake(&c, std::chrono::milliseconds(20), &meta)) continue;
    const std::int64_t taken_ns = rt::MonotonicNs();
    taken_.fetch_add(1, std::memory_order_relaxed);
    CommandPod p = FromMsg(c);
    p.from_expected_writer = gate.Expected(meta.writer_guid, taken_ns);
    writer_changes_.store(gate.changes(), std::memory_order_relaxed);
    // When DDS received it (this thread wakes a little later), else now.
    const bool stamped = meta.reception_mono_ns > 0 && meta.reception_mono_ns <= taken_ns;
    p.receive_mono_ns = stamped ? meta.reception_mono_ns : taken_ns;
    if (stamped) dds_stamped_.fetch_add(1, std::memory_order_relaxed);
    (void)loop_.commands_in().Push(p);  // a full queue means the loop is gone
  }
}

void CommandIntake::Stop() {
  stop_.store(true, std::memory_order_release);
  dds_.commands().Wake();
}

void CommandIntake::Finish(NodeResult* r) const {
  r->commands_taken = taken();
  r->commands_dds_stamped = dds_stamped_.load(std::memory_order_relaxed);
  r->command_writer_changes = writer_changes_.load(std::memory_order_relaxed);
}

}  // namespace xvert::sim::node
