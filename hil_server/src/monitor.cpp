// hil_monitor's aggregation (monitor.hpp): rates, sequence accounting,
// attitude error and liveliness verdicts, and the two report formats.
#include "xvert/hil/monitor.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "xvert/msg/loop_stats_names.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::hil {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr std::array<const char*, kMonTopics> kTopicNames = {
    "xvert_sensor_frame", "xvert_actuator_command", "xvert_vehicle_state",
    "xvert_fc_telemetry", "xvert_loop_stats",       "xvert_link_stats"};

std::size_t Index(MonTopic t) { return static_cast<std::size_t>(t); }

template <class T, std::size_t N>
std::array<double, 4> ToQuat(const std::array<T, N>& q) {
  static_assert(N == 4);
  return {double(q[0]), double(q[1]), double(q[2]), double(q[3])};
}

// printf into a std::string.
template <class... Args>
void Append(std::string* out, const char* fmt, Args... args) {
  char buf[1024];
  const int n = std::snprintf(buf, sizeof buf, fmt, args...);
  if (n > 0) out->append(buf, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buf - 1));
}

double Ms(std::int64_t ns) { return double(ns) * 1e-6; }
double Us(std::int64_t ns) { return double(ns) * 1e-3; }

std::string JsonStrings(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + rt::JsonQuote(v[i]);
  return out + "]";
}

std::string JsonLatency(const msg::LatencySummary& l) {
  std::string out;
  Append(&out,
         "{\"count\": %" PRIu64 ", \"min_us\": %.1f, \"p50_us\": %.1f, \"p90_us\": %.1f, \"p99_us\": %.1f, "
         "\"p999_us\": %.1f, \"max_us\": %.1f}",
         static_cast<std::uint64_t>(l.count()), Us(l.min_ns()), Us(l.p50_ns()), Us(l.p90_ns()), Us(l.p99_ns()),
         Us(l.p999_ns()), Us(l.max_ns()));
  return out;
}

std::string JsonVerdict(const SourceVerdict& v) {
  std::string out;
  Append(&out, "{\"state\": \"%s\", \"silent_for_s\": %.3f}", ToString(v.state), double(v.silent_for_ns) * 1e-9);
  return out;
}

std::string JsonAttitude(const AttitudeError& a) {
  if (a.n == 0) return "null";
  std::string out;
  Append(&out, "{\"n\": %" PRIu64 ", \"last_deg\": %.3f, \"mean_deg\": %.3f, \"max_deg\": %.3f}", a.n, a.last_deg,
         a.mean_deg, a.max_deg);
  return out;
}

std::string Seconds(std::int64_t ns) {
  std::string out;
  Append(&out, "%.1f s", double(ns) * 1e-9);
  return out;
}

std::string VerdictText(const char* who, const SourceVerdict& v, const char* alive, const char* silent) {
  std::string out = std::string("  ") + who + ": ";
  switch (v.state) {
    case Liveness::kNeverSeen:
      return out + "not seen";
    case Liveness::kAlive:
      return out + alive;
    case Liveness::kIdle:
      return out + "idle (no frames to answer)";
    case Liveness::kSilent:
      return out + silent + " for " + Seconds(v.silent_for_ns);
  }
  return out;
}

}  // namespace

const char* TopicName(MonTopic t) { return kTopicNames[Index(t)]; }

const char* ToString(Liveness l) {
  switch (l) {
    case Liveness::kNeverSeen:
      return "never_seen";
    case Liveness::kAlive:
      return "alive";
    case Liveness::kSilent:
      return "silent";
    case Liveness::kIdle:
      return "idle";
  }
  return "?";
}

bool MonitorConfig::Validate(std::string* error) const {
  if (fc_silent_after_ns <= 0 || stream_silent_after_ns <= 0 || stats_silent_after_ns <= 0) {
    if (error) *error = "monitor: every silence threshold must be positive";
    return false;
  }
  if (stream_silent_after_ns < fc_silent_after_ns) {
    if (error) *error = "monitor: the stream silence threshold must be at least the FC's";
    return false;
  }
  return true;
}

double QuaternionAngleRad(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  double dot = 0.0, na = 0.0, nb = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    dot += a[i] * b[i];
    na += a[i] * a[i];
    nb += b[i] * b[i];
  }
  if (na <= 0.0 || nb <= 0.0) return 0.0;
  // |dot|: q and -q are one attitude.
  const double c = std::min(1.0, std::fabs(dot) / std::sqrt(na * nb));
  return 2.0 * std::acos(c);
}

void MonitorAggregator::AttAccum::Add(double deg) {
  ++n;
  last = deg;
  sum += deg;
  max = std::max(max, deg);
}

MonitorAggregator::MonitorAggregator(const MonitorConfig& config, std::int64_t start_ns)
    : cfg_(config), start_ns_(start_ns), window_start_ns_(start_ns) {}

void MonitorAggregator::Count(MonTopic t, std::int64_t rx_ns) {
  Stream& s = streams_[Index(t)];
  ++s.received;
  ++s.in_window;
  s.last_rx_ns = rx_ns;
}

void MonitorAggregator::Sequence(MonTopic t, std::uint32_t run_id, std::uint64_t seq) {
  streams_[Index(t)].seq.Add(run_id, seq);
}

const MonitorAggregator::RefSlot* MonitorAggregator::Ref(std::uint32_t run_id, std::uint64_t seq) const {
  const RefSlot& r = refs_[seq % kRefWindow];
  return r.valid && r.run_id == run_id && r.seq == seq ? &r : nullptr;
}

void MonitorAggregator::OnFrame(const msg::SensorFrame& m, std::int64_t rx_ns) {
  Count(MonTopic::kSensorFrame, rx_ns);
  if (!have_run_ || m.run_id() != run_id_) {
    have_run_ = true;
    run_id_ = m.run_id();
    ++runs_seen_;
  }
  if (first_frame_rx_ns_ < 0) first_frame_rx_ns_ = rx_ns;
  Sequence(MonTopic::kSensorFrame, m.run_id(), m.seq());
  RefSlot& r = refs_[m.seq() % kRefWindow];
  r = {true, m.run_id(), m.seq(), ToQuat(m.q_ref())};
}

void MonitorAggregator::OnCommand(const msg::ActuatorCommand& m, std::int64_t rx_ns) {
  Count(MonTopic::kActuatorCommand, rx_ns);
  Sequence(MonTopic::kActuatorCommand, m.run_id(), m.frame_seq());
  const auto src = static_cast<std::size_t>(m.source());
  if (src < by_source_window_.size()) {
    ++by_source_window_[src];
    ++by_source_total_[src];
  }
  if (m.source() == msg::COMMAND_FC) last_fc_reply_ns_ = rx_ns;
}

void MonitorAggregator::OnState(const msg::VehicleState& m, std::int64_t rx_ns) {
  Count(MonTopic::kVehicleState, rx_ns);
  Sequence(MonTopic::kVehicleState, m.run_id(), m.seq());
  command_age_steps_ = m.command_age_steps();
  if (const RefSlot* r = Ref(m.run_id(), m.seq())) att_truth_.Add(QuaternionAngleRad(m.q(), r->q) * kRadToDeg);
}

void MonitorAggregator::OnTelemetry(const msg::FcTelemetry& m, std::int64_t rx_ns) {
  Count(MonTopic::kFcTelemetry, rx_ns);
  Sequence(MonTopic::kFcTelemetry, m.run_id(), m.frame_seq());
  last_fc_reply_ns_ = rx_ns;
  if (const RefSlot* r = Ref(m.run_id(), m.frame_seq()))
    att_fc_.Add(QuaternionAngleRad(ToQuat(m.q_est()), r->q) * kRadToDeg);
}

void MonitorAggregator::OnLoopStats(const msg::LoopStats& m, std::int64_t rx_ns) {
  Count(MonTopic::kLoopStats, rx_ns);
  loop_ = m;
  have_loop_ = true;
}

void MonitorAggregator::OnLinkStats(const msg::LinkStats& m, std::int64_t rx_ns) {
  Count(MonTopic::kLinkStats, rx_ns);
  if (have_link_) {
    prev_link_ = link_;
    prev_link_rx_ns_ = link_rx_ns_;
    have_prev_link_ = true;
  }
  link_ = m;
  link_rx_ns_ = rx_ns;
  have_link_ = true;
}

std::int64_t MonitorAggregator::Age(MonTopic t, std::int64_t now_ns) const {
  const std::int64_t last = streams_[Index(t)].last_rx_ns;
  return last < 0 ? -1 : std::max<std::int64_t>(0, now_ns - last);
}

SourceVerdict MonitorAggregator::Simulator(std::int64_t now_ns) const {
  // Frames are its heartbeat; the ground truth too if frames are not read.
  std::int64_t age = Age(MonTopic::kSensorFrame, now_ns);
  const std::int64_t state_age = Age(MonTopic::kVehicleState, now_ns);
  if (age < 0 || (state_age >= 0 && state_age < age)) age = state_age;
  if (age < 0) return {};
  if (age > cfg_.stream_silent_after_ns) return {Liveness::kSilent, age};
  return {Liveness::kAlive, 0};
}

SourceVerdict MonitorAggregator::Server(std::int64_t now_ns) const {
  // LinkStats once a second, and the commands and telemetry it forwards.
  std::int64_t age = Age(MonTopic::kLinkStats, now_ns);
  if (age < 0) return {};
  if (age <= cfg_.stats_silent_after_ns) return {Liveness::kAlive, 0};
  for (MonTopic t : {MonTopic::kActuatorCommand, MonTopic::kFcTelemetry}) {
    const std::int64_t a = Age(t, now_ns);
    if (a >= 0 && a <= cfg_.stream_silent_after_ns) return {Liveness::kAlive, 0};
  }
  return {Liveness::kSilent, age};
}

SourceVerdict MonitorAggregator::Fc(std::int64_t now_ns) const {
  // Without a HIL server there is no FC link (SIL, or a responder).
  if (last_fc_reply_ns_ < 0 && !have_link_) return {};
  const std::int64_t frame_age = Age(MonTopic::kSensorFrame, now_ns);
  if (frame_age < 0 || frame_age > cfg_.stream_silent_after_ns) return {Liveness::kIdle, 0};
  // Frames kept coming for fc_silent_after_ns after the newest reply (or,
  // if it never answered while we watched, after the first frame we saw).
  // Measured up to the newest frame, not to now: when the simulator stops,
  // the FC has nothing left to answer and is not to blame.
  const std::int64_t since = last_fc_reply_ns_ >= 0 ? last_fc_reply_ns_ : first_frame_rx_ns_;
  const std::int64_t last_frame = streams_[Index(MonTopic::kSensorFrame)].last_rx_ns;
  if (last_frame - since > cfg_.fc_silent_after_ns) return {Liveness::kSilent, std::max<std::int64_t>(0, now_ns - since)};
  return {Liveness::kAlive, 0};
}

MonitorSnapshot MonitorAggregator::Snapshot(std::int64_t now_ns) const {
  MonitorSnapshot s;
  s.elapsed_ns = now_ns - start_ns_;
  s.window_ns = now_ns - window_start_ns_;
  const double window_s = double(std::max<std::int64_t>(s.window_ns, 1)) * 1e-9;
  s.have_run = have_run_;
  s.run_id = run_id_;
  s.runs_seen = runs_seen_;
  for (std::size_t i = 0; i < kMonTopics; ++i) {
    const Stream& in = streams_[i];
    StreamFigures& f = s.streams[i];
    f.received = in.received;
    f.in_window = in.in_window;
    f.rate_hz = double(in.in_window) / window_s;
    f.age_ns = Age(static_cast<MonTopic>(i), now_ns);
    f.gaps = in.seq.missing();
    f.out_of_order = in.seq.duplicates() + in.seq.reordered();
  }
  s.commands_by_source_window = by_source_window_;
  s.commands_by_source_total = by_source_total_;
  s.have_link = have_link_;
  if (have_link_) {
    s.link = link_;
    s.link_age_ns = Age(MonTopic::kLinkStats, now_ns);
  }
  if (have_prev_link_ && link_rx_ns_ > prev_link_rx_ns_ && link_.run_id() == prev_link_.run_id()) {
    const double dt = double(link_rx_ns_ - prev_link_rx_ns_) * 1e-9;
    auto rate = [dt](std::uint64_t now, std::uint64_t before) {
      return now >= before ? double(now - before) / dt : 0.0;
    };
    s.link_rates.valid = true;
    s.link_rates.frames_hz = rate(link_.frames_sent(), prev_link_.frames_sent());
    s.link_rates.answered_hz = rate(link_.replies_on_time() + link_.replies_late(),
                                    prev_link_.replies_on_time() + prev_link_.replies_late());
    s.link_rates.lost_hz = rate(link_.replies_lost(), prev_link_.replies_lost());
  }
  s.have_loop = have_loop_;
  if (have_loop_) {
    s.loop = loop_;
    s.loop_age_ns = Age(MonTopic::kLoopStats, now_ns);
  }
  auto att = [](const AttAccum& a) {
    AttitudeError e;
    e.n = a.n;
    if (a.n > 0) {
      e.last_deg = a.last;
      e.mean_deg = a.sum / double(a.n);
      e.max_deg = a.max;
    }
    return e;
  };
  s.att_truth = att(att_truth_);
  s.att_fc_estimate = att(att_fc_);
  s.command_age_steps = command_age_steps_;
  s.simulator = Simulator(now_ns);
  s.server = Server(now_ns);
  s.fc = Fc(now_ns);
  return s;
}

void MonitorAggregator::CloseWindow(std::int64_t now_ns) {
  window_start_ns_ = now_ns;
  for (Stream& s : streams_) s.in_window = 0;
  by_source_window_ = {};
  att_truth_ = {};
  att_fc_ = {};
}

RigIdentity IdentifyRig(const std::vector<PeerInfo>& peers) {
  static constexpr std::array<const char*, 3> kSimulatorTopics = {"xvert_sensor_frame", "xvert_vehicle_state",
                                                                  "xvert_loop_stats"};
  static constexpr std::array<const char*, 2> kServerTopics = {"xvert_actuator_command", "xvert_link_stats"};
  auto writes_any = [](const PeerInfo& p, const auto& topics) {
    for (const auto& w : p.writes)
      for (const char* t : topics)
        if (w == t) return true;
    return false;
  };
  RigIdentity id;
  std::string server_name;
  for (const PeerInfo& p : peers) {
    if (writes_any(p, kSimulatorTopics)) {
      id.is_rig = true;
      if (id.name.empty()) id.name = p.rig;
    } else if (writes_any(p, kServerTopics)) {
      id.is_rig = true;
      if (server_name.empty()) server_name = p.rig;
    }
  }
  if (id.name.empty()) id.name = server_name;
  return id;
}

std::string LabRigLabel(const RigIdentity& rig, const std::string& partition, const std::vector<std::string>& taken) {
  if (rig.name.empty() || std::find(taken.begin(), taken.end(), rig.name) != taken.end()) return partition;
  return rig.name;
}

std::string LabHeader() {
  std::string out;
  Append(&out, "%-16s %-22s %9s %9s %18s %17s %9s  %s", "rig", "partition", "rate [Hz]", "steps",
         "RTT p99 1s/all[us]", "lost", "overruns", "FC");
  return out;
}

std::string FormatLabLine(const MonitorContext& c, const MonitorSnapshot& s) {
  std::string out;
  const StreamFigures& frames = s.streams[Index(MonTopic::kSensorFrame)];
  Append(&out, "%-16s %-22s %9.1f", c.rig.empty() ? "-" : c.rig.c_str(), c.partition.c_str(), frames.rate_hz);
  if (s.have_loop)
    Append(&out, " %9" PRIu64, static_cast<std::uint64_t>(s.loop.steps()));
  else
    Append(&out, " %9s", "-");
  if (s.have_link) {
    const msg::LinkStats& l = s.link;
    Append(&out, " %8.0f / %7.0f", Us(l.rtt_window().p99_ns()), Us(l.rtt_total().p99_ns()));
    const auto sent = static_cast<std::uint64_t>(l.frames_sent());
    const auto lost = static_cast<std::uint64_t>(l.replies_lost());
    char share[32];
    std::snprintf(share, sizeof share, "(%.2f %%)", sent > 0 ? 100.0 * double(lost) / double(sent) : 0.0);
    Append(&out, " %7" PRIu64 " %-9s", lost, share);
  } else {
    Append(&out, " %18s %17s", "-", "-");
  }
  if (s.have_loop)
    Append(&out, " %9" PRIu64, static_cast<std::uint64_t>(s.loop.overruns()));
  else
    Append(&out, " %9s", "-");
  switch (s.fc.state) {
    case Liveness::kNeverSeen:
      out += "  none";
      break;
    case Liveness::kAlive:
      out += "  answering";
      break;
    case Liveness::kIdle:
      out += "  idle";
      break;
    case Liveness::kSilent:
      Append(&out, "  NOT ANSWERING for %.1f s", double(s.fc.silent_for_ns) * 1e-9);
      break;
  }
  if (s.simulator.state == Liveness::kSilent) Append(&out, "; simulator SILENT for %.1f s", double(s.simulator.silent_for_ns) * 1e-9);
  return out;
}

std::string FormatMonitor(const MonitorContext& c, const MonitorSnapshot& s) {
  std::string out;
  Append(&out, "xvert hil_monitor   domain %d   partition %s", c.domain_id, c.partition.c_str());
  if (!c.rig.empty()) Append(&out, "   rig %s", c.rig.c_str());
  Append(&out, "   t %.1f s", double(s.elapsed_ns) * 1e-9);
  if (s.have_run) Append(&out, "   run %u", s.run_id);
  out += "\n\n";
  Append(&out, "  %-24s %10s %9s %10s %7s %7s %8s\n", "topic", "rate [Hz]", "total", "age [ms]", "gaps", "ooo",
         "writers");
  for (std::size_t i = 0; i < kMonTopics; ++i) {
    const StreamFigures& f = s.streams[i];
    Append(&out, "  %-24s %10.1f %9" PRIu64, kTopicNames[i], f.rate_hz, f.received);
    if (f.age_ns >= 0)
      Append(&out, " %10.1f", Ms(f.age_ns));
    else
      Append(&out, " %10s", "-");
    Append(&out, " %7" PRIu64 " %7" PRIu64, f.gaps, f.out_of_order);
    if (f.writers >= 0)
      Append(&out, " %8d\n", f.writers);
    else
      Append(&out, " %8s\n", "-");
  }
  const auto& w = s.commands_by_source_window;
  Append(&out, "  commands in the last %.1f s: FC %" PRIu64 ", failsafe %" PRIu64 ", SIL %" PRIu64 "\n\n",
         double(s.window_ns) * 1e-9, w[msg::COMMAND_FC], w[msg::COMMAND_FAILSAFE], w[msg::COMMAND_SIL]);

  if (s.have_link) {
    const msg::LinkStats& l = s.link;
    Append(&out,
           "FC link (LinkStats, %.1f s old): frames %" PRIu64 "  on time %" PRIu64 "  late %" PRIu64
           "  lost %" PRIu64 "  dup %" PRIu64 "  ooo %" PRIu64 "  rejected %" PRIu64 "  reboots %" PRIu64 "\n",
           double(s.link_age_ns) * 1e-9, static_cast<std::uint64_t>(l.frames_sent()),
           static_cast<std::uint64_t>(l.replies_on_time()), static_cast<std::uint64_t>(l.replies_late()),
           static_cast<std::uint64_t>(l.replies_lost()), static_cast<std::uint64_t>(l.replies_duplicate()),
           static_cast<std::uint64_t>(l.replies_out_of_order()), static_cast<std::uint64_t>(l.rejected_packets()),
           static_cast<std::uint64_t>(l.fc_reboots()));
    const msg::LatencySummary& r = l.rtt_window();
    const msg::LatencySummary& t = l.rtt_total();
    Append(&out, "  RTT [us] last second: p50 %.0f  p90 %.0f  p99 %.0f  max %.0f   whole run: p50 %.0f  p99 %.0f  "
                 "p99.9 %.0f  max %.0f\n",
           Us(r.p50_ns()), Us(r.p90_ns()), Us(r.p99_ns()), Us(r.max_ns()), Us(t.p50_ns()), Us(t.p99_ns()),
           Us(t.p999_ns()), Us(t.max_ns()));
    Append(&out, "  jitter %.1f us", l.jitter_ns() * 1e-3);
    if (s.link_rates.valid)
      Append(&out, "   per second: frames %.0f  answered %.0f  lost %.0f", s.link_rates.frames_hz,
             s.link_rates.answered_hz, s.link_rates.lost_hz);
    out += "\n";
  } else {
    out += "FC link: no LinkStats (no HIL server in this partition)\n";
  }
  if (s.have_loop) {
    const msg::LoopStats& l = s.loop;
    Append(&out, "Simulator loop (LoopStats, %.1f s old): %.1f Hz, steps %" PRIu64 ", %s", double(s.loop_age_ns) * 1e-9,
           l.rate_hz(), static_cast<std::uint64_t>(l.steps()), l.realtime() ? "real-time" : "NOT real-time");
    if (l.realtime()) Append(&out, " (SCHED_FIFO %d, CPU %d)", static_cast<int>(l.priority()), static_cast<int>(l.cpu()));
    Append(&out, "\n  overruns %" PRIu64 "  missed deadlines %" PRIu64 "  command timeouts %" PRIu64
                 "  frames dropped %" PRIu64 "\n",
           static_cast<std::uint64_t>(l.overruns()), static_cast<std::uint64_t>(l.missed_deadlines()),
           static_cast<std::uint64_t>(l.command_timeouts()), static_cast<std::uint64_t>(l.frames_dropped()));
    const msg::LatencySummary& ww = l.wakeup_window();
    const msg::LatencySummary& wt = l.wakeup_total();
    Append(&out, "  wake-up latency [us] last second: p50 %.0f  p99 %.0f  max %.0f   whole run: p99 %.0f  max %.0f\n",
           Us(ww.p50_ns()), Us(ww.p99_ns()), Us(ww.max_ns()), Us(wt.p99_ns()), Us(wt.max_ns()));
    const msg::LatencySummary& ld = l.loop_delay_total();
    Append(&out, "  loop delay the plant felt [us] (commands in effect %s): p50 %.0f  p99 %.0f  max %.0f  (n %" PRIu64
                 "); stale commands %" PRIu64 "\n",
           l.apply_mode() == 1 ? "at the next frame" : "at arrival", Us(ld.p50_ns()), Us(ld.p99_ns()),
           Us(ld.max_ns()), static_cast<std::uint64_t>(ld.count()), static_cast<std::uint64_t>(l.commands_stale()));
    std::uint64_t refused = 0;
    for (const auto n : l.commands_rejected()) refused += n;
    Append(&out, "  commands refused before the plant %" PRIu64, refused);
    for (std::size_t i = 0; i < msg::kCommandRejectNames.size(); ++i)
      if (l.commands_rejected()[i] > 0)
        Append(&out, ", %s %" PRIu64, msg::kCommandRejectNames[i].data(),
               static_cast<std::uint64_t>(l.commands_rejected()[i]));
    const std::size_t action = l.failsafe_action();
    Append(&out, "; failsafe %s: command path %s, stale %" PRIu64 " times, longest %.0f ms\n",
           action < msg::kFailsafeActionNames.size() ? msg::kFailsafeActionNames[action].data() : "?",
           l.failsafe_engaged() ? "STALE NOW" : "fresh", static_cast<std::uint64_t>(l.stale_events()),
           l.rate_hz() > 0 ? double(l.failsafe_longest_periods()) / l.rate_hz() * 1e3 : 0.0);
  } else {
    out += "Simulator loop: no LoopStats yet\n";
  }
  out += "Attitude error against the reference:";
  if (s.att_truth.n > 0)
    Append(&out, " truth %.2f deg (window mean %.2f, max %.2f)", s.att_truth.last_deg, s.att_truth.mean_deg,
           s.att_truth.max_deg);
  if (s.att_fc_estimate.n > 0) Append(&out, "%s FC estimate %.2f deg", s.att_truth.n > 0 ? ";" : "", s.att_fc_estimate.last_deg);
  if (s.att_truth.n == 0 && s.att_fc_estimate.n == 0) out += " -";
  if (s.command_age_steps >= 0) Append(&out, "; command age %" PRId64 " steps", s.command_age_steps);
  out += "\n\nConnected:\n";
  for (const PeerInfo& p : c.peers) {
    // A Fast DDS GUID prefix is vendor, host, process, participant: show
    // the process's part, which tells processes of one name apart.
    const char* id = p.id.size() >= 16 ? p.id.c_str() + 8 : p.id.c_str();
    Append(&out, "  %-20s %.8s  writes", p.name.empty() ? "(unnamed)" : p.name.c_str(), id);
    for (const auto& t : p.writes) out += " " + t;
    if (p.writes.empty()) out += " -";
    out += "; reads";
    for (const auto& t : p.reads) out += " " + t;
    if (p.reads.empty()) out += " -";
    out += "\n";
  }
  if (c.peers.empty()) out += "  no other DDS participant discovered\n";
  out += VerdictText("simulator", s.simulator, "publishing", "SILENT") + "\n";
  out += VerdictText("HIL server", s.server, "publishing", "SILENT") + "\n";
  if (s.fc.state == Liveness::kNeverSeen)
    out += "  FC: none (no HIL server: SIL, or no FC link)\n";
  else
    out += VerdictText("FC", s.fc, "answering", "NOT ANSWERING") + "\n";
  return out;
}

std::string MonitorJson(const MonitorContext& c, const MonitorSnapshot& s, const char* event) {
  std::string out;
  Append(&out, "{\"event\": \"%s\", \"t_s\": %.3f, \"window_s\": %.3f, \"domain\": %d, \"partition\": ", event,
         double(s.elapsed_ns) * 1e-9, double(s.window_ns) * 1e-9, c.domain_id);
  out += rt::JsonQuote(c.partition);
  out += ", \"rig\": " + (c.rig.empty() ? std::string("null") : rt::JsonQuote(c.rig));
  if (s.have_run)
    Append(&out, ", \"run_id\": %u", s.run_id);
  else
    out += ", \"run_id\": null";
  Append(&out, ", \"runs_seen\": %" PRIu64 ", \"topics\": {", s.runs_seen);
  for (std::size_t i = 0; i < kMonTopics; ++i) {
    const StreamFigures& f = s.streams[i];
    Append(&out,
           "%s\"%s\": {\"rate_hz\": %.2f, \"in_window\": %" PRIu64 ", \"received\": %" PRIu64
           ", \"age_ms\": %.1f, \"gaps\": %" PRIu64 ", \"out_of_order\": %" PRIu64 ", \"writers\": %d}",
           i ? ", " : "", kTopicNames[i], f.rate_hz, f.in_window, f.received, f.age_ns < 0 ? -1.0 : Ms(f.age_ns),
           f.gaps, f.out_of_order, f.writers);
  }
  const auto& cw = s.commands_by_source_window;
  const auto& ct = s.commands_by_source_total;
  Append(&out,
         "}, \"commands_by_source\": {\"window\": {\"fc\": %" PRIu64 ", \"failsafe\": %" PRIu64 ", \"sil\": %" PRIu64
         "}, \"total\": {\"fc\": %" PRIu64 ", \"failsafe\": %" PRIu64 ", \"sil\": %" PRIu64 "}}",
         cw[msg::COMMAND_FC], cw[msg::COMMAND_FAILSAFE], cw[msg::COMMAND_SIL], ct[msg::COMMAND_FC],
         ct[msg::COMMAND_FAILSAFE], ct[msg::COMMAND_SIL]);
  out += ", \"link\": ";
  if (s.have_link) {
    const msg::LinkStats& l = s.link;
    Append(&out,
           "{\"age_s\": %.3f, \"run_id\": %u, \"frames_sent\": %" PRIu64 ", \"on_time\": %" PRIu64 ", \"late\": %" PRIu64
           ", \"lost\": %" PRIu64 ", \"duplicate\": %" PRIu64 ", \"out_of_order\": %" PRIu64 ", \"rejected\": %" PRIu64
           ", \"reboots\": %" PRIu64 ", \"jitter_us\": %.2f, \"rtt_window\": ",
           double(s.link_age_ns) * 1e-9, static_cast<unsigned>(l.run_id()), static_cast<std::uint64_t>(l.frames_sent()),
           static_cast<std::uint64_t>(l.replies_on_time()), static_cast<std::uint64_t>(l.replies_late()),
           static_cast<std::uint64_t>(l.replies_lost()), static_cast<std::uint64_t>(l.replies_duplicate()),
           static_cast<std::uint64_t>(l.replies_out_of_order()), static_cast<std::uint64_t>(l.rejected_packets()),
           static_cast<std::uint64_t>(l.fc_reboots()), l.jitter_ns() * 1e-3);
    out += JsonLatency(l.rtt_window()) + ", \"rtt_total\": " + JsonLatency(l.rtt_total()) +
           ", \"fc_proc_total\": " + JsonLatency(l.fc_proc_total()) + ", \"network_total\": " +
           JsonLatency(l.network_total()) + ", \"server_downlink_total\": " + JsonLatency(l.server_downlink_total()) +
           ", \"server_uplink_total\": " + JsonLatency(l.server_uplink_total());
    if (s.link_rates.valid)
      Append(&out, ", \"per_second\": {\"frames\": %.1f, \"answered\": %.1f, \"lost\": %.1f}}", s.link_rates.frames_hz,
             s.link_rates.answered_hz, s.link_rates.lost_hz);
    else
      out += ", \"per_second\": null}";
  } else {
    out += "null";
  }
  out += ", \"loop\": ";
  if (s.have_loop) {
    const msg::LoopStats& l = s.loop;
    Append(&out,
           "{\"age_s\": %.3f, \"run_id\": %u, \"steps\": %" PRIu64 ", \"sim_time_s\": %.3f, \"realtime\": %s, "
           "\"priority\": %d, \"cpu\": %d, \"rate_hz\": %.2f, \"overruns\": %" PRIu64 ", \"missed_deadlines\": %" PRIu64
           ", \"command_timeouts\": %" PRIu64 ", \"commands_received\": %" PRIu64 ", \"frames_dropped\": %" PRIu64
           ", \"no_command_steps\": %" PRIu64 ", \"wakeup_window\": ",
           double(s.loop_age_ns) * 1e-9, static_cast<unsigned>(l.run_id()), static_cast<std::uint64_t>(l.steps()),
           l.sim_time_s(), l.realtime() ? "true" : "false", static_cast<int>(l.priority()), static_cast<int>(l.cpu()),
           l.rate_hz(), static_cast<std::uint64_t>(l.overruns()), static_cast<std::uint64_t>(l.missed_deadlines()),
           static_cast<std::uint64_t>(l.command_timeouts()), static_cast<std::uint64_t>(l.commands_received()),
           static_cast<std::uint64_t>(l.frames_dropped()), static_cast<std::uint64_t>(l.no_command_steps()));
    out += JsonLatency(l.wakeup_window()) + ", \"wakeup_total\": " + JsonLatency(l.wakeup_total()) +
           ", \"compute_total\": " + JsonLatency(l.compute_total()) +
           ", \"loop_delay_total\": " + JsonLatency(l.loop_delay_total()) +
           ", \"apply_mode\": " + (l.apply_mode() == 1 ? "\"next_frame\"" : "\"arrival\"") +
           ", \"commands_stale\": " + std::to_string(static_cast<std::uint64_t>(l.commands_stale())) +
           ", \"commands_refused\": {";
    for (std::size_t i = 0; i < msg::kCommandRejectNames.size(); ++i)
      out += (i ? ", \"" : "\"") + std::string(msg::kCommandRejectNames[i]) +
             "\": " + std::to_string(static_cast<std::uint64_t>(l.commands_rejected()[i]));
    const std::size_t action = l.failsafe_action();
    out += std::string("}, \"failsafe\": {\"action\": \"") +
           (action < msg::kFailsafeActionNames.size() ? msg::kFailsafeActionNames[action].data() : "?") +
           "\", \"stale_now\": " + (l.failsafe_engaged() ? "true" : "false") +
           ", \"stale_events\": " + std::to_string(static_cast<std::uint64_t>(l.stale_events())) +
           ", \"stale_periods\": " + std::to_string(static_cast<std::uint64_t>(l.failsafe_periods())) +
           ", \"longest_periods\": " + std::to_string(static_cast<std::uint64_t>(l.failsafe_longest_periods())) + "}}";
  } else {
    out += "null";
  }
  out += ", \"attitude_error\": {\"truth\": " + JsonAttitude(s.att_truth) +
         ", \"fc_estimate\": " + JsonAttitude(s.att_fc_estimate) + "}";
  Append(&out, ", \"command_age_steps\": %" PRId64, s.command_age_steps);
  out += ", \"sources\": {\"simulator\": " + JsonVerdict(s.simulator) + ", \"server\": " + JsonVerdict(s.server) +
         ", \"fc\": " + JsonVerdict(s.fc) + "}, \"participants\": [";
  for (std::size_t i = 0; i < c.peers.size(); ++i) {
    const PeerInfo& p = c.peers[i];
    out += (i ? ", " : "") + std::string("{\"name\": ") + rt::JsonQuote(p.name) + ", \"id\": " + rt::JsonQuote(p.id) +
           ", \"rig\": " + (p.rig.empty() ? std::string("null") : rt::JsonQuote(p.rig)) +
           ", \"writes\": " + JsonStrings(p.writes) + ", \"reads\": " + JsonStrings(p.reads) + "}";
  }
  out += "]}";
  return out;
}

}  // namespace xvert::hil
