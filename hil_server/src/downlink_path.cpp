#include "downlink_path.hpp"

#include "xvert/rt/clock.hpp"

namespace xvert::hil {

namespace {

// The frame's fields into d, but its send time. The sensors saturate where
// the wire format's ranges end (a noisy sonar just above the ground can
// read slightly negative; a hard ground contact can exceed 16 g): clamp as
// the real sensors would, and say so (true), rather than send a frame the
// FC must reject.
bool ToDownlink(const msg::SensorFrame& f, link::Downlink* d) {
  d->flags = f.sonar_timeout() ? 1u : 0u;
  d->run_id = f.run_id();
  d->seq = static_cast<std::uint32_t>(f.seq());
  bool clamped = false;
  auto clamp = [&clamped](float v, float lo, float hi) {
    const float c = v < lo ? lo : (v > hi ? hi : v);
    clamped = clamped || c != v;
    return c;
  };
  for (int i = 0; i < 3; ++i) {
    d->acc_mps2[i] = clamp(f.acc_mps2()[static_cast<size_t>(i)], -link::kAccLimitMps2, link::kAccLimitMps2);
    d->gyr_radps[i] = clamp(f.gyr_radps()[static_cast<size_t>(i)], -link::kGyrLimitRadps, link::kGyrLimitRadps);
    d->w_ref_radps[i] = f.w_ref_radps()[static_cast<size_t>(i)];
  }
  d->sonar_m = clamp(f.sonar_m(), link::kSonarMinM, link::kSonarMaxM);
  d->u_ref_mps = f.u_ref_mps();
  d->pd_ref_m = f.pd_ref_m();
  for (int i = 0; i < 4; ++i) d->q_ref[i] = f.q_ref()[static_cast<size_t>(i)];
  return clamped;
}

}  // namespace

DownlinkPath::DownlinkPath(FcLink& fc, dds::Reader<msg::SensorFrame>& frames, const LinkScheduling& scheduling)
    : fc_(fc),
      frames_(frames),
      scheduling_(scheduling),
      sent_q_(std::make_unique<rt::SpscQueue<SentFrame, 8192>>()),
      time_q_(std::make_unique<rt::SpscQueue<DownlinkTime, 1024>>()) {}

void DownlinkPath::OnFrames() {
  EnterOnFirstFrame();
  while (frames_.TakeWithWriter(&f_, &f_writer_)) {
    const std::int64_t taken_ns = rt::MonotonicNs();  // the reader handed the sample over
    taken_.Count(f_.run_id(), f_.seq());
    dds_hop_out_.Record(taken_ns - static_cast<std::int64_t>(f_.send_mono_ns()));
    Send(taken_ns);
  }
}

void DownlinkPath::EnterOnFirstFrame() {
  const pthread_t self = pthread_self();
  bool known = false;
  for (std::size_t i = 0; i < thread_count_; ++i) known = known || pthread_equal(threads_[i], self);
  if (!known && thread_count_ < threads_.size()) {
    threads_[thread_count_++] = self;
    const std::string p = scheduling_.Enter();
    if (placement_.empty()) placement_ = p;
  }
}

void DownlinkPath::Send(std::int64_t taken_ns) {
  link::Downlink d{};
  if (ToDownlink(f_, &d)) ++sensors_clamped_;
  d.send_time_ns = static_cast<std::uint64_t>(rt::MonotonicNs());
  const std::size_t n = link::EncodeDownlink(d, buf_.data(), buf_.size());
  // Announce the frame before it goes out, so that its reply can never be
  // seen before the frame is.
  if (!sent_q_->Push({d.run_id, d.seq, static_cast<std::int64_t>(d.send_time_ns),
                      static_cast<std::int64_t>(f_.send_mono_ns()), f_writer_})) {
    ++sent_dropped_;
    return;
  }
  const std::int64_t send_ns = rt::MonotonicNs();
  if (fc_.Send(buf_.data(), n, d.seq)) {
    // Dropped (not blocked) if the uplink thread is behind: the
    // distribution then misses a sample, the link goes on.
    const std::int64_t sent_ns = rt::MonotonicNs();
    (void)time_q_->Push({sent_ns - taken_ns, sent_ns - send_ns});
  }
}

void DownlinkPath::Count(ServerResult* r) const {
  r->dds_hop_out = dds_hop_out_.Summary();
  r->sensors_clamped = sensors_clamped_;
  r->frames_taken = taken_.taken();
  r->frames_missed = taken_.missed();
  r->joined_at_seq = taken_.joined_at_seq();
}

}  // namespace xvert::hil
