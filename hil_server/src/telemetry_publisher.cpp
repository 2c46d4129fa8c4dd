#include "telemetry_publisher.hpp"

#include "xvert/rt/realtime.hpp"

namespace xvert::hil {

namespace {

constexpr std::int64_t kMatchLookNs = 100'000'000;  // the thread's look at the matches, at least this often

}  // namespace

TelemetryPublisher::TelemetryPublisher(dds::Writer<msg::FcTelemetry>& writer, int dds_priority)
    : writer_(writer), dds_priority_(dds_priority), thread_([this] { Run(); }) {}

void TelemetryPublisher::Push(const link::Uplink& u) {
  if (!wanted_.load(std::memory_order_relaxed)) return;
  const Sample s{u.run_id,   u.echo_seq,   u.boot_id,    u.loop_counter, u.fc_proc_ns,
                 {u.q_est[0], u.q_est[1], u.q_est[2], u.q_est[3]},     u.u_est_mps, u.pd_est_m};
  if (!queue_.Push(s)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  signal_.Notify();
}

void TelemetryPublisher::Stop() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  signal_.Notify();
  thread_.join();
}

void TelemetryPublisher::Run() {
  const rt::ScopedFifo fifo(dds_priority_);  // as Fast DDS's own threads run
  msg::FcTelemetry m;  // made once and reused (fastddsgen's constructor registers type objects)
  std::uint32_t seen = signal_.Seen();
  for (;;) {
    wanted_.store(writer_.matched() > 0, std::memory_order_relaxed);
    const bool stopping = stop_.load(std::memory_order_acquire);
    bool any = false;
    Sample s;
    while (queue_.Pop(&s)) {
      any = true;
      m.run_id(s.run_id);
      m.frame_seq(s.frame_seq);
      m.boot_id(s.boot_id);
      m.loop_counter(s.loop_counter);
      m.fc_proc_ns(s.fc_proc_ns);
      m.q_est({s.q_est[0], s.q_est[1], s.q_est[2], s.q_est[3]});
      m.u_est_mps(s.u_est_mps);
      m.pd_est_m(s.pd_est_m);
      if (writer_.Write(m)) written_.fetch_add(1, std::memory_order_relaxed);
    }
    if (stopping && !any) return;
    if (!any) {
      signal_.WaitFor(seen, kMatchLookNs);
      seen = signal_.Seen();
    }
  }
}

}  // namespace xvert::hil
