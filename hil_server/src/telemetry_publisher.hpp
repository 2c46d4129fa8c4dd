// The FC's telemetry (FcTelemetry: the estimate of every forwarded reply)
// off the real-time uplink thread, by the rig's real-time hand-off
// (xvert/rt/hand_off.hpp): the uplink thread copies the reply's fields into
// a lock-free queue and notifies; this class's own thread writes them to
// DDS, so that the only DDS write on the uplink thread is the command's.
// Best effort, as the topic is (volatile, KEEP_LAST): while no reader is
// matched nothing is handed over (wanted: the thread's look at the writer's
// matches, at least every 100 ms); a full queue (a stalled DDS) drops the
// sample, counted.
//
// Threads: Push from the uplink thread (real-time safe: a copy and at most
// one futex wake); the thread of its own, made in the constructor, on the
// constructing thread's CPUs and, as Fast DDS's threads, SCHED_FIFO at the
// rig's dds_priority when it is above 0; Stop from the owner.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#include "xvert/dds/participant.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/rt/hand_off.hpp"
#include "xvert/rt/spsc_queue.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

class TelemetryPublisher {
 public:
  TelemetryPublisher(dds::Writer<msg::FcTelemetry>& writer, int dds_priority);
  ~TelemetryPublisher() { Stop(); }
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  // The telemetry of reply u, when a reader is matched. Real-time safe.
  void Push(const link::Uplink& u);
  // Writes what is queued, then joins the thread. Idempotent.
  void Stop();

  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  struct Sample {
    std::uint32_t run_id, frame_seq, boot_id, loop_counter;
    std::uint32_t fc_proc_ns;
    float q_est[4], u_est_mps, pd_est_m;
  };
  void Run();

  dds::Writer<msg::FcTelemetry>& writer_;
  const int dds_priority_;
  rt::SpscQueue<Sample, 256> queue_;
  rt::HandOffSignal signal_;
  std::atomic<bool> wanted_{false}, stop_{false};
  std::atomic<std::uint64_t> written_{0}, dropped_{0};
  std::thread thread_;
};

}  // namespace xvert::hil
