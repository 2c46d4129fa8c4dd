// The emulated board: the flight controller, its boot identity and its
// counters, behind whatever link carries the downlinks (exchange_loop.hpp:
// UDP or CAN). Per received downlink, as the firmware does
// (controllers/arduino/xvert_fc/xvert_fc.ino):
//   1. decode; on any DecodeError drop it, count it by reason, do not reply
//      (a line on stderr for the first of each reason, unless quiet);
//   2.-3. the exchange every FC of the rig shares (xvert/fc/exchange.hpp): on
//      the first valid frame of a new run_id, Reset(q_hover, sonar_m);
//      FlightController::Step(z, y_ref); the reply's fields;
//   4. wait as processing_delay.hpp models it;
//   5. fc_proc_ns = now - the downlink's receive stamp, measured just before
//      encoding and sending;
//   6. send the reply; loop_counter +1 per reply.
// boot_id is random and non-zero at start; the first reply after a boot has
// the estimator_reset flag. reboot_after N simulates a reboot after every N
// replies since the last boot (test aid): new boot_id, loop_counter back to
// 0, estimator and controller Reset, the run forgotten; for
// reboot_downtime_ns after it the board is deaf.
//
// Construction allocates (and opens the entropy source); HandleMessage() is
// real-time safe (no allocation, no system call other than clock reads, the
// optional sleep and the send).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>

#include "processing_delay.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/fc/exchange.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::emulator {

class EmulatedFc {
 public:
  struct Options {
    ProcessingDelay::Options delay;
    std::uint64_t reboot_after = 0;  // 0: never
    std::int64_t reboot_downtime_ns = 0;  // after a reboot, deaf for this long (a real board boots)
    bool quiet = false;
  };

  struct Stats {
    std::uint64_t datagrams = 0;  // from the accepted source, malformed ones included
    std::uint64_t valid = 0;
    std::uint64_t replies = 0;
    std::uint64_t send_failed = 0;
    std::uint64_t run_resets = 0;  // Reset() on a new run_id
    std::uint64_t boots = 1;
    std::uint64_t dropped_booting = 0;  // datagrams that arrived during a reboot's downtime
    std::array<std::uint64_t, link::kDecodeErrorCount> drops{};  // by DecodeError (kOk unused)
    rt::LatencyHistogram proc_ns;
    rt::LatencyHistogram proc_window_ns;  // since the last soak summary (ResetWindow)
    rt::LatencyHistogram m0_ns;           // --m0-time: the modelled M0+ time each reply waited for
    std::int64_t m0_total_ns = 0;         // ... and their sum (exact: the histogram rounds)
    std::uint64_t drops_total() const {
      std::uint64_t n = 0;
      for (std::uint64_t d : drops) n += d;
      return n;
    }
  };

  EmulatedFc(const ctrl::FlightControllerParams& p, const Options& o);

  const char* config_error() const { return config_error_; }
  std::uint32_t boot_id() const { return state_.boot_id; }
  std::uint32_t first_boot_id() const { return first_boot_id_; }
  const Stats& stats() const { return stats_; }
  void ResetWindow() { stats_.proc_window_ns.Reset(); }

  // One received downlink, whatever carried it.
  struct Received {
    const std::uint8_t* buf = nullptr;
    std::size_t len = 0;
    std::size_t wire_len = 0;
    bool truncated = false;
    std::int64_t rx_mono_ns = 0;
    const char* source = nullptr;  // "a.b.c.d:port", "CAN can0 id 0x120": for the drop line
  };

  // One received message of any transport: decode, step, wait, reply:
  // send(bytes, len, echo_seq) puts the reply on the link (to the message's
  // source) and says whether it went out. Real-time safe if send is.
  template <typename SendFn>
  void HandleMessage(const Received& dg, SendFn&& send) {
    ++stats_.datagrams;
    if (dg.rx_mono_ns < booting_until_ns_) {
      ++stats_.dropped_booting;  // the board is still booting: nobody listens
      return;
    }
    link::Downlink d;
    const link::DecodeError e = dg.truncated ? link::DecodeError::kTooLong : link::DecodeDownlink(dg.buf, dg.len, &d);
    if (e != link::DecodeError::kOk) {
      Drop(e, dg);
      return;
    }
    ++stats_.valid;

    link::Uplink u;
    if (fc::Exchange(fc_, state_, d, &u).new_run) {
      ++stats_.run_resets;
      run_frame_ = 0;
    }
    Wait(dg.rx_mono_ns);
    const std::int64_t proc = rt::MonotonicNs() - dg.rx_mono_ns;
    u.fc_proc_ns = static_cast<std::uint32_t>(std::clamp<std::int64_t>(proc, 1, 0xFFFFFFFF));
    std::uint8_t tx[link::kUplinkSize];
    const std::size_t n = link::EncodeUplink(u, tx, sizeof tx);
    if (send(tx, n, u.echo_seq)) {
      ++stats_.replies;
      ++replies_since_boot_;
      stats_.proc_ns.Record(proc);
      stats_.proc_window_ns.Record(proc);
    } else {
      ++stats_.send_failed;
    }
    if (opt_.reboot_after > 0 && replies_since_boot_ >= opt_.reboot_after) Reboot();
  }

 private:
  // Power-on: a new random boot_id (never 0, never the previous one), the
  // loop counter at 0, the estimators and laws at rest, no run known.
  void Boot();
  // --reboot-after: a boot, counted, and deaf for the downtime.
  void Reboot();
  // Step 4 for the frame of this run that arrived at rx_mono_ns.
  void Wait(std::int64_t rx_mono_ns);
  void Drop(link::DecodeError e, const Received& dg);

  Options opt_;
  ctrl::FlightController fc_;
  const char* config_error_ = nullptr;
  ProcessingDelay delay_;
  std::random_device entropy_;  // the emulator's "hardware random source" for boot_id (opened once, at start-up)
  fc::ExchangeState state_;  // boot_id, loop_counter, the run
  std::uint32_t first_boot_id_ = 0;
  std::uint64_t replies_since_boot_ = 0;
  std::int64_t booting_until_ns_ = 0;
  std::uint64_t run_frame_ = 0;  // valid frames since the run began (--m0-time's step)
  Stats stats_;
};

}  // namespace xvert::emulator
