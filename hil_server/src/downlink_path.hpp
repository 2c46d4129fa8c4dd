// The downlink: every SensorFrame taken from DDS goes out to the FC as one
// Downlink message (drivers/PROTOCOL.md), timed.
//
// It runs on DDS's own receive thread (Reader::OnData): the frame goes out
// to the FC from the thread that received it, one thread hop and one
// wake-up less per frame than a thread waiting on the reader. That thread
// enters the link threads' scheduling on its first frame (a second receive
// thread, e.g. UDP beside shared memory, on its own).
//
// Per frame, on the server's clock:
//   taken     the reader handed the sample over
//   DDS hop   taken - the simulator's send_mono_ns (dds_hop_out)
//   send      stamped into the message (send_time_ns), echoed by the FC
//   announce  SentFrame to the uplink thread before the frame goes out, so
//             that its reply can never be seen before the frame is (a full
//             queue: the frame is not sent, counted in sent_dropped)
//   timing    server downlink = sendto returned - taken, of which the part
//             inside sendto (DownlinkTime, to the uplink thread; dropped,
//             not blocked, if that thread is behind: the distribution then
//             misses a sample, the link goes on)
//
// Threads: OnFrames on the DDS receive thread (calls never overlap); the
// Pop* on the uplink thread; the rest after Reader::OnData({}) returned.
#pragma once

#include <pthread.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "link_scheduling.hpp"
#include "taken_frames.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/spsc_queue.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

// Downlink thread -> uplink thread: a frame about to go out.
struct SentFrame {
  std::uint32_t run_id;
  std::uint32_t seq;
  std::int64_t send_ns;        // server clock, also on the wire
  std::int64_t frame_mono_ns;  // the simulator's send time of the frame
  std::array<std::uint8_t, 16> writer;  // the frame's DDS writer (dds::SampleMeta::writer_guid)
};

// Downlink thread -> uplink thread: a frame's server-downlink time, and the
// part of it spent in sendto (the rest is the server's code).
struct DownlinkTime {
  std::int64_t total_ns, sendto_ns;
};

class DownlinkPath {
 public:
  DownlinkPath(FcLink& fc, dds::Reader<msg::SensorFrame>& frames, const LinkScheduling& scheduling);

  // Takes every frame the reader holds and sends each (DDS receive thread).
  void OnFrames();

  // Uplink thread.
  bool PopSent(SentFrame* s) { return sent_q_->Pop(s); }
  bool PopTime(DownlinkTime* t) { return time_q_->Pop(t); }
  const TakenFrames& taken() const { return taken_; }

  // After the downlink stopped.
  const rt::LatencyHistogram& dds_hop_out() const { return dds_hop_out_; }
  std::uint64_t sent_dropped() const { return sent_dropped_; }
  std::uint64_t sensors_clamped() const { return sensors_clamped_; }
  // The first downlink thread's placement; empty when no frame came.
  const std::string& placement() const { return placement_; }
  // dds_hop_out, sensors_clamped and the frames taken, missed and where
  // the server joined into r.
  void Count(ServerResult* r) const;

 private:
  void EnterOnFirstFrame();
  void Send(std::int64_t taken_ns);

  FcLink& fc_;
  dds::Reader<msg::SensorFrame>& frames_;
  LinkScheduling scheduling_;
  TakenFrames taken_;
  rt::LatencyHistogram dds_hop_out_;
  std::uint64_t sent_dropped_ = 0, sensors_clamped_ = 0;
  std::string placement_;
  std::array<pthread_t, 4> threads_{};
  std::size_t thread_count_ = 0;
  msg::SensorFrame f_;
  std::array<std::uint8_t, 16> f_writer_{};
  std::array<std::uint8_t, link::kDownlinkSize> buf_{};
  std::unique_ptr<rt::SpscQueue<SentFrame, 8192>> sent_q_;
  std::unique_ptr<rt::SpscQueue<DownlinkTime, 1024>> time_q_;
};

}  // namespace xvert::hil
