// xvert_fc_probe: a test client for a flight controller on the FC link
// (xvert_fc_emulator or the board). Encodes downlinks with the real codec
// (xvert/link/protocol.hpp), sends them one at a time, and checks each reply
// against the protocol's promises:
//   - every valid frame gets exactly one reply, which decodes, with run_id,
//     echo_seq and echo_send_time_ns echoed;
//   - boot_id non-zero and constant, loop_counter +1 per reply, the
//     estimator_reset flag only on the first reply after a boot;
//   - fc_proc_ns > 0, below --max-proc-us and at least --min-proc-us;
//   - with --expect-reboot-after N: a new boot_id, loop_counter 0 and
//     estimator_reset at replies N+1, 2N+1, ...;
//   - with --new-run-at K: frame K starts a new run_id and replays frame 1's
//     inputs, so a controller that Reset()s on the new run answers with
//     exactly reply 1's outputs;
//   - with --malformed K: K datagrams of each kind of damage (one per
//     DecodeError reason) get no reply.
// Prints one line: "fc_probe: PASS ..." (exit 0) or "fc_probe: FAIL <reason>"
// (exit 1); exit 2 for bad usage or a socket that cannot be opened.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/clock.hpp"

namespace {

namespace link = xvert::link;
namespace rt = xvert::rt;

constexpr std::int64_t kNsPerMs = 1'000'000;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

[[noreturn]] void Fail(const std::string& why) {
  std::printf("fc_probe: FAIL %s\n", why.c_str());
  std::fflush(stdout);
  std::exit(1);
}

// The inputs of frame index i of a run: hover at 1 m with a slow wobble of
// the rates, so that the controller's state depends on its history (and a
// Reset is visible in its outputs).
link::Downlink Frame(std::uint32_t run_id, std::uint32_t seq, int i) {
  link::Downlink d;
  d.run_id = run_id;
  d.seq = seq;
  const float t = 0.005f * static_cast<float>(i);
  d.acc_mps2[0] = 9.8065f + 0.2f * std::sin(3.0f * t);
  d.acc_mps2[1] = 0.1f * std::cos(2.0f * t);
  d.acc_mps2[2] = -0.1f * std::sin(1.5f * t);
  d.gyr_radps[0] = 0.3f * std::sin(2.0f * t);
  d.gyr_radps[1] = -0.2f * std::sin(1.0f * t);
  d.gyr_radps[2] = 0.1f * std::cos(4.0f * t);
  d.sonar_m = 1.0f + 0.01f * std::sin(t);
  d.u_ref_mps = 0.0f;
  d.pd_ref_m = -1.0f;  // flying: the attitude laws are active
  return d;
}

struct Malformed {
  const char* what;
  std::vector<std::uint8_t> bytes;
};

// One datagram per DecodeError reason, each damaged in one way only.
std::vector<Malformed> MakeMalformed(std::uint32_t run_id) {
  namespace o = link::downlink_offset;
  std::uint8_t good[link::kDownlinkSize];
  link::Downlink d = Frame(run_id, 0xDEAD0000u, 0);
  link::EncodeDownlink(d, good, sizeof good);
  auto recrc = [](std::vector<std::uint8_t>& b) {
    const std::uint32_t c = link::Crc32(b.data(), o::kCrc);
    for (int i = 0; i < 4; ++i) b[o::kCrc + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(c >> (8 * i));
  };
  std::vector<Malformed> m;
  const std::vector<std::uint8_t> base(good, good + sizeof good);
  {
    Malformed x{"too_short", std::vector<std::uint8_t>(base.begin(), base.end() - 1)};
    m.push_back(x);
  }
  {
    Malformed x{"too_long", base};
    x.bytes.push_back(0);
    m.push_back(x);
  }
  {
    Malformed x{"bad_magic", base};
    x.bytes[o::kMagic] ^= 0x01;
    recrc(x.bytes);
    m.push_back(x);
  }
  {
    Malformed x{"bad_version", base};
    x.bytes[o::kVersion] = 2;
    recrc(x.bytes);
    m.push_back(x);
  }
  {
    Malformed x{"bad_type", base};
    x.bytes[o::kType] = link::kTypeUplink;
    recrc(x.bytes);
    m.push_back(x);
  }
  {
    Malformed x{"bad_checksum", base};
    x.bytes[o::kSonar] ^= 0x40;  // a flipped bit in the payload, CRC left as it was
    m.push_back(x);
  }
  {
    Malformed x{"reserved_not_zero", base};
    x.bytes[o::kReserved] = 1;
    recrc(x.bytes);
    m.push_back(x);
  }
  {
    link::Downlink n = d;
    n.acc_mps2[1] = std::numeric_limits<float>::quiet_NaN();
    Malformed x{"non_finite_float", std::vector<std::uint8_t>(link::kDownlinkSize)};
    link::EncodeDownlink(n, x.bytes.data(), x.bytes.size());
    m.push_back(x);
  }
  {
    link::Downlink r = d;
    r.sonar_m = 20.0f;  // beyond kSonarMaxM
    Malformed x{"out_of_range", std::vector<std::uint8_t>(link::kDownlinkSize)};
    link::EncodeDownlink(r, x.bytes.data(), x.bytes.size());
    m.push_back(x);
  }
  return m;
}

// Waits up to timeout_ns for one datagram; true with its bytes in buf.
bool ReceiveOne(link::UdpTransport& udp, std::uint8_t* buf, std::size_t cap, link::UdpTransport::Datagram* dg,
                std::int64_t timeout_ns) {
  const std::int64_t deadline = rt::MonotonicNs() + timeout_ns;
  for (;;) {
    if (udp.Receive(buf, cap, dg)) return true;
    const std::int64_t left = deadline - rt::MonotonicNs();
    if (left <= 0) return false;
    udp.WaitReadable(left);
  }
}

bool SamePayload(const link::Uplink& a, const link::Uplink& b) {
  const float fa[] = {a.delta_right_rad, a.delta_left_rad, a.tau_right, a.tau_left, a.q_est[0], a.q_est[1],
                      a.q_est[2],        a.q_est[3],       a.u_est_mps, a.pd_est_m};
  const float fb[] = {b.delta_right_rad, b.delta_left_rad, b.tau_right, b.tau_left, b.q_est[0], b.q_est[1],
                      b.q_est[2],        b.q_est[3],       b.u_est_mps, b.pd_est_m};
  return std::memcmp(fa, fb, sizeof fa) == 0;
}

struct ProbeOptions {
  std::string address = "127.0.0.1", bind = "127.0.0.1";
  std::uint16_t port = link::kDefaultFcPort;
  int frames = 200, malformed_each = 0, new_run_at = 0;
  double rate_hz = 200.0, min_proc_us = 0.0, max_proc_us = 5000.0, timeout_ms = 500.0;
  std::uint32_t run_id = 7, seq0 = 0xFFFFFF00u;  // seq wraps during a long check
  std::uint64_t reboot_after = 0;
  bool expect_fresh = false;
};

void DeclareOptions(CLI::App& app, ProbeOptions* o) {
  app.add_option("--address", o->address, "the FC's IPv4 address");
  app.add_option("--bind", o->bind, "local IPv4 address to send from (0.0.0.0: any interface)");
  app.add_option("--port", o->port, "the FC's UDP port");
  app.add_option("--frames", o->frames, "valid frames to send")->check(CLI::Range(1, 10'000'000));
  app.add_option("--rate-hz", o->rate_hz, "frame rate (one frame at a time: the next waits for the reply)")
      ->check(CLI::Range(1.0, 10000.0));
  app.add_option("--run-id", o->run_id, "run_id of the frames");
  app.add_option("--seq0", o->seq0, "seq of the first frame");
  app.add_option("--timeout-ms", o->timeout_ms, "how long to wait for each reply")->check(CLI::Range(1.0, 60000.0));
  app.add_option("--min-proc-us", o->min_proc_us, "fail if fc_proc_ns is below this");
  app.add_option("--max-proc-us", o->max_proc_us, "fail if fc_proc_ns is at or above this");
  app.add_option("--expect-reboot-after", o->reboot_after, "expect a reboot after every N replies");
  app.add_flag("--expect-fresh-boot", o->expect_fresh, "the first reply must be the first since boot");
  app.add_option("--new-run-at", o->new_run_at, "frame K (1-based) starts run_id + 1 with frame 1's inputs");
  app.add_option("--malformed", o->malformed_each, "first send K datagrams of each kind of damage; none may be answered")
      ->check(CLI::Range(0, 1000));
}

// The socket to the FC; null (the reason printed) when it cannot be opened.
std::unique_ptr<link::UdpTransport> OpenSocket(const ProbeOptions& o) {
  link::UdpConfig uc;
  uc.bind_address = o.bind;
  uc.bind_port = 0;
  uc.peer_address = o.address;
  uc.peer_port = o.port;
  std::string err;
  auto udp = link::UdpTransport::Open(uc, &err);
  if (!udp) std::printf("fc_probe: cannot open the socket: %s\n", err.c_str());
  return udp;
}

// 1. Malformed datagrams: none may be answered. Each is followed by a short
//    quiet period; a reply then (to any of them) fails the check. Returns
//    how many were sent.
int SendMalformed(const ProbeOptions& o, link::UdpTransport& udp) {
  std::uint8_t rx[512];
  link::UdpTransport::Datagram dg;
  int sent = 0;
  if (o.malformed_each <= 0) return sent;
  const std::vector<Malformed> bad = MakeMalformed(o.run_id);
  for (int k = 0; k < o.malformed_each; ++k) {
    for (const Malformed& m : bad) {
      if (!udp.Send(m.bytes.data(), m.bytes.size())) Fail(std::string("cannot send the ") + m.what + " datagram");
      ++sent;
      if (ReceiveOne(udp, rx, sizeof rx, &dg, 20 * kNsPerMs)) {
        Fail(std::string("got a ") + std::to_string(dg.len) + "-byte reply to a malformed (" + m.what + ") datagram");
      }
    }
  }
  return sent;
}

// The promises on the replies to the valid frames, checked reply by reply
// in this order: it decodes; run_id, echo_seq and echo_send_time_ns echo
// the frame; boot_id non-zero; fc_proc_ns in (0, --max-proc-us) and at
// least --min-proc-us; boot_id constant, loop_counter +1 and estimator_reset
// clear, but for the first reply (--expect-fresh-boot: loop_counter 0 and
// estimator_reset) and the expected reboots (a new boot_id, loop_counter 0,
// estimator_reset); with --new-run-at K, reply K equals reply 1 and reply
// K + 1 differs from reply K. The first broken promise Fail()s.
class ReplyChecker {
 public:
  explicit ReplyChecker(const ProbeOptions& o) : o_(o) {}

  // Reply k (1-based), len bytes at rx, to the frame d.
  void Check(int k, const link::Downlink& d, const std::uint8_t* rx, std::size_t len) {
    link::Uplink u;
    const link::DecodeError e = link::DecodeUplink(rx, len, &u);
    const std::string at = "reply " + std::to_string(k) + " (seq " + std::to_string(d.seq) + "): ";
    if (e != link::DecodeError::kOk) Fail(at + "does not decode: " + link::ToString(e));
    CheckEcho(at, d, u);
    CheckBoot(k, at, u);
    if (o_.new_run_at > 1 && k == o_.new_run_at && !SamePayload(u, first_))
      Fail(at + "the first reply of the new run differs from reply 1 for the same inputs (no Reset on the new run_id?)");
    if (o_.new_run_at > 1 && k == o_.new_run_at + 1 && SamePayload(u, prev_))
      Fail(at + "outputs did not change with the inputs");
    proc_min_ = std::min(proc_min_, u.fc_proc_ns);
    proc_max_ = std::max(proc_max_, u.fc_proc_ns);
    proc_sum_ += u.fc_proc_ns;
    prev_ = u;
  }

  // The PASS line, after n replies.
  void PrintPass(int n, int malformed_sent) const {
    std::printf("fc_probe: PASS %d frames, %d replies, %d malformed unanswered, boot_id 0x%08x (%d boot(s) seen), "
                "last loop_counter %u, fc_proc min %.1f us mean %.1f us max %.1f us\n",
                n, n, malformed_sent, prev_.boot_id, boots_seen_, prev_.loop_counter, proc_min_ * 1e-3,
                static_cast<double>(proc_sum_) / n * 1e-3, proc_max_ * 1e-3);
  }

 private:
  void CheckEcho(const std::string& at, const link::Downlink& d, const link::Uplink& u) const {
    if (u.echo_seq != d.seq) Fail(at + "echo_seq " + std::to_string(u.echo_seq) + " (a duplicate or stray reply?)");
    if (u.echo_send_time_ns != d.send_time_ns) Fail(at + "echo_send_time_ns not echoed");
    if (u.run_id != d.run_id) Fail(at + "run_id " + std::to_string(u.run_id) + ", sent " + std::to_string(d.run_id));
    if (u.boot_id == 0) Fail(at + "boot_id 0");
    if (u.fc_proc_ns == 0) Fail(at + "fc_proc_ns 0");
    if (static_cast<double>(u.fc_proc_ns) >= o_.max_proc_us * 1e3)
      Fail(at + "fc_proc_ns " + std::to_string(u.fc_proc_ns) + " ns, limit " + Num(o_.max_proc_us) + " us");
    if (static_cast<double>(u.fc_proc_ns) < o_.min_proc_us * 1e3)
      Fail(at + "fc_proc_ns " + std::to_string(u.fc_proc_ns) + " ns below the expected " + Num(o_.min_proc_us) + " us");
  }

  void CheckBoot(int k, const std::string& at, const link::Uplink& u) {
    const bool reboot_due = o_.reboot_after > 0 && k > 1 && static_cast<std::uint64_t>(k - 1) % o_.reboot_after == 0;
    if (k == 1) {
      if (o_.expect_fresh && (u.loop_counter != 0 || !u.estimator_reset()))
        Fail(at + "first reply after boot has loop_counter " + std::to_string(u.loop_counter) + " and estimator_reset " +
             (u.estimator_reset() ? "set" : "clear"));
      first_ = u;
    } else if (reboot_due) {
      if (u.boot_id == prev_.boot_id) Fail(at + "expected a reboot (new boot_id), boot_id unchanged");
      if (u.loop_counter != 0) Fail(at + "after the reboot loop_counter is " + std::to_string(u.loop_counter));
      if (!u.estimator_reset()) Fail(at + "after the reboot the estimator_reset flag is clear");
      ++boots_seen_;
    } else {
      if (u.boot_id != prev_.boot_id) Fail(at + "boot_id changed unexpectedly");
      if (u.loop_counter != prev_.loop_counter + 1)
        Fail(at + "loop_counter " + std::to_string(u.loop_counter) + " after " + std::to_string(prev_.loop_counter));
      if (u.estimator_reset()) Fail(at + "estimator_reset set without a reboot");
    }
  }

  const ProbeOptions& o_;
  link::Uplink first_{}, prev_{};
  std::uint32_t proc_min_ = UINT32_MAX, proc_max_ = 0;
  std::uint64_t proc_sum_ = 0;
  int boots_seen_ = 1;
};

// 2. Valid frames, one at a time, at --rate-hz; each reply checked; then
//    exactly one reply per frame: nothing more may come.
void SendFrames(const ProbeOptions& o, link::UdpTransport& udp, ReplyChecker* check) {
  std::uint8_t rx[512];
  link::UdpTransport::Datagram dg;
  const auto period_ns = static_cast<std::int64_t>(1e9 / o.rate_hz);
  const auto timeout_ns = static_cast<std::int64_t>(o.timeout_ms * 1e6);
  std::int64_t next = rt::MonotonicNs();
  for (int k = 1; k <= o.frames; ++k) {
    const bool second_run = o.new_run_at > 0 && k >= o.new_run_at;
    const std::uint32_t rid = second_run ? o.run_id + 1 : o.run_id;
    const int input_index = second_run ? k - o.new_run_at : k - 1;
    const std::uint32_t seq = o.seq0 + static_cast<std::uint32_t>(k - 1);
    link::Downlink d = Frame(rid, seq, input_index);
    d.send_time_ns = static_cast<std::uint64_t>(rt::MonotonicNs());
    std::uint8_t tx[link::kDownlinkSize];
    const std::size_t n = link::EncodeDownlink(d, tx, sizeof tx);
    if (!udp.Send(tx, n)) Fail("cannot send frame seq " + std::to_string(seq));
    if (!ReceiveOne(udp, rx, sizeof rx, &dg, timeout_ns)) {
      Fail("no reply to frame " + std::to_string(k) + " (seq " + std::to_string(seq) + ") within " +
           Num(o.timeout_ms) + " ms");
    }
    check->Check(k, d, rx, dg.truncated ? sizeof rx + 1 : dg.len);

    next += period_ns;
    if (next > rt::MonotonicNs()) rt::SleepUntilNs(next);
    else next = rt::MonotonicNs();
  }
  if (ReceiveOne(udp, rx, sizeof rx, &dg, 100 * kNsPerMs)) Fail("an extra reply after the last frame");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Check a flight controller's replies on the FC link"};
  ProbeOptions o;
  DeclareOptions(app, &o);
  CLI11_PARSE(app, argc, argv);

  const std::unique_ptr<link::UdpTransport> udp = OpenSocket(o);
  if (!udp) return 2;
  const int malformed_sent = SendMalformed(o, *udp);
  ReplyChecker check(o);
  SendFrames(o, *udp, &check);
  check.PrintPass(o.frames, malformed_sent);
  return 0;
}
