// Offline replay of a candump log of the FC link: see can_replay.hpp.
#include "xvert/hil/can_replay.hpp"

#include <cinttypes>
#include <cstdio>
#include <memory>
#include <sstream>

#include "xvert/link/candump_replay.hpp"
#include "xvert/hil/report_text.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::hil {
namespace {

std::string Key(link::DecodeError e) {
  std::string s = link::ToString(e);
  for (char& c : s) {
    if (c == ' ' || c == '-') c = '_';
  }
  return s;
}

}  // namespace

CanReplayResult ReplayCandump(std::istream& in, const std::string& name, const CanReplayOptions& o) {
  CanReplayResult res;
  link::CandumpReplay source(in, name, o.iface);
  link::CanMessageReceiver rx(o.base_id, /*take_downlink=*/true, /*take_uplink=*/true);
  auto monitor = std::make_unique<LinkMonitor>(o.monitor);
  LinkCounters previous_runs{};
  rt::LatencyHistogram rtt_all, fc_all, network_all;
  std::uint32_t run_id = 0;
  bool have_run = false;
  std::int64_t down_start_ns = 0;  // stamp of the fragment 0 that opened the downlink in progress
  std::int64_t first_ns = 0, last_ns = 0;
  // Send stamps of the frames in the monitor's window, for the exchange list.
  std::vector<std::int64_t> sent_at(LinkMonitor::kWindow, 0);

  auto settle_run = [&] {
    monitor->Expire(INT64_MAX, [&](std::uint32_t seq) {
      res.exchanges.push_back({run_id, seq, sent_at[seq % LinkMonitor::kWindow], 0, 0, 0, monitor->boot_id(), true,
                               ReplyClass::kOnTime, false});
    });
    previous_runs += monitor->counters();
    rtt_all.Merge(monitor->rtt());
    fc_all.Merge(monitor->fc_time());
    network_all.Merge(monitor->network());
  };

  link::CandumpReplay::Entry e;
  while (source.Next(&e)) {
    const std::int64_t now = e.realtime_ns;
    if (res.frames++ == 0) first_ns = now;
    last_ns = now;
    monitor->Expire(now, [&](std::uint32_t seq) {
      res.exchanges.push_back({run_id, seq, sent_at[seq % LinkMonitor::kWindow], 0, 0, 0, monitor->boot_id(), true,
                               ReplyClass::kOnTime, false});
    });
    // A downlink's send time is its first fragment's: remember the stamp of
    // a fragment 0 that the reassembly takes as a start (not a repeat).
    const bool down_start = e.frame.id == link::CanDownlinkId(o.base_id) && e.frame.len > 0 &&
                            link::CanHeaderIndex(e.frame.data[0]) == 0;
    const std::uint64_t dups_before = rx.counters().downlink.duplicate_fragments;
    const link::CanDirection d = rx.Push(e.frame);
    if (down_start && rx.counters().downlink.duplicate_fragments == dups_before) down_start_ns = now;

    if (d == link::CanDirection::kDownlink) {
      link::Downlink dl{};
      const link::DecodeError err = link::DecodeDownlink(rx.message(d), link::kDownlinkSize, &dl);
      if (err != link::DecodeError::kOk) {
        ++res.downlink_decode_errors[static_cast<std::size_t>(err)];
        continue;
      }
      ++res.downlinks;
      if (!have_run || dl.run_id != run_id) {
        if (have_run) settle_run();
        monitor = std::make_unique<LinkMonitor>(o.monitor);
        run_id = dl.run_id;
        have_run = true;
        ++res.runs;
      }
      monitor->OnSent(dl.seq, down_start_ns);
      sent_at[dl.seq % LinkMonitor::kWindow] = down_start_ns;
    } else if (d == link::CanDirection::kUplink) {
      link::Uplink u{};
      const link::DecodeError err = link::DecodeUplink(rx.message(d), link::kUplinkSize, &u);
      if (err != link::DecodeError::kOk) {
        ++res.uplink_decode_errors[static_cast<std::size_t>(err)];
        continue;
      }
      ++res.uplinks;
      if (!have_run || u.run_id != run_id) {
        ++res.other_run;
        continue;
      }
      const LinkMonitor::Result r = monitor->OnReply(u, now);
      if (r.first) {
        res.exchanges.push_back({u.run_id, u.echo_seq, now - r.rtt_ns, now, r.rtt_ns, r.fc_ns, u.boot_id, false, r.cls,
                                 r.out_of_order});
      }
    }
  }
  // As the server at its end: frames still within lost_after_ns of the last
  // stamp stay outstanding.
  previous_runs += monitor->counters();
  rtt_all.Merge(monitor->rtt());
  fc_all.Merge(monitor->fc_time());
  network_all.Merge(monitor->network());
  res.link = previous_runs;
  res.jitter_ns = monitor->jitter_ns();
  res.rtt = rtt_all.Summary();
  res.fc_time = fc_all.Summary();
  res.network = network_all.Summary();
  res.can = rx.counters();
  res.lines = source.lines();
  res.bad_lines = source.bad_lines();
  res.other_iface = source.other_iface();
  res.time_steps_back = source.time_steps_back();
  res.errors = source.errors();
  res.span_s = double(last_ns - first_ns) * 1e-9;
  return res;
}

std::string FormatCanReplayReport(const std::string& name, const CanReplayOptions& o, const CanReplayResult& r) {
  std::ostringstream os;
  const LinkCounters& c = r.link;
  char ids[64];
  std::snprintf(ids, sizeof ids, "ids 0x%03X/0x%03X", link::CanDownlinkId(o.base_id), link::CanUplinkId(o.base_id));
  os << "candump replay: " << name << (o.iface.empty() ? "" : " (" + o.iface + ")") << ", " << ids << ", late after "
     << double(o.monitor.late_after_ns) * 1e-6 << " ms, lost after " << double(o.monitor.lost_after_ns) * 1e-6
     << " ms, " << r.runs << " simulator run(s), " << r.span_s << " s of log\n";
  os << "  log: " << r.lines << " lines, " << r.frames << " frames, " << r.bad_lines << " malformed, "
     << r.other_iface << " of other interfaces, " << r.time_steps_back << " stamps going back; frames of other ids "
     << r.can.foreign_id << "\n";
  for (const std::string& e : r.errors) os << "    " << e << "\n";
  os << "  downlink reassembly: " << ReassemblyText(r.can.downlink) << "\n";
  os << "  uplink reassembly:   " << ReassemblyText(r.can.uplink) << "\n";
  os << "  decoded: downlinks " << r.downlinks << ", replies " << r.uplinks << "; rejected:";
  bool any = false;
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    const auto e = static_cast<link::DecodeError>(i);
    if (r.downlink_decode_errors[i]) os << " downlink " << Key(e) << " " << r.downlink_decode_errors[i] << ",";
    if (r.uplink_decode_errors[i]) os << " reply " << Key(e) << " " << r.uplink_decode_errors[i] << ",";
    any = any || r.downlink_decode_errors[i] || r.uplink_decode_errors[i];
  }
  os << (any ? "" : " none,") << " other run " << r.other_run << "\n";
  os << "  frames sent " << c.frames_sent << ": replies on time " << c.on_time << ", late " << c.late << ", lost "
     << c.lost << ", still outstanding " << c.outstanding << "; duplicates " << c.duplicate << ", out of order "
     << c.out_of_order << ", after loss " << c.after_loss << ", unknown seq " << c.unknown << ", FC reboots "
     << c.reboots << "\n";
  os << "  [us]\n";
  os << LatencyLine("FC link round trip (downlink frame 0 -> last reply frame)", r.rtt);
  os << LatencyLine("FC processing (its receive -> send)", r.fc_time);
  os << LatencyLine("network (round trip - FC processing)", r.network);
  char b[96];
  std::snprintf(b, sizeof b, "  RFC 3550 jitter of the round trip %.1f us\n", r.jitter_ns * 1e-3);
  os << b;
  return os.str();
}

std::string CanReplayJson(const CanReplayOptions& o, const CanReplayResult& r) {
  const LinkCounters& c = r.link;
  std::ostringstream os;
  os << "{\n  \"transport\": \"can\",\n  \"base_id\": " << o.base_id << ",\n  \"iface\": " << rt::JsonQuote(o.iface)
     << ",\n  \"lines\": " << r.lines << ",\n  \"frames\": " << r.frames << ",\n  \"bad_lines\": " << r.bad_lines
     << ",\n  \"other_iface\": " << r.other_iface << ",\n  \"time_steps_back\": " << r.time_steps_back
     << ",\n  \"foreign_id\": " << r.can.foreign_id << ",\n  \"downlink_reassembly\": " << ReassemblyJson(r.can.downlink)
     << ",\n  \"uplink_reassembly\": " << ReassemblyJson(r.can.uplink) << ",\n  \"downlinks\": " << r.downlinks
     << ",\n  \"replies\": " << r.uplinks << ",\n  \"decode_errors\": {";
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    os << (i > 1 ? ", " : "") << "\"" << Key(static_cast<link::DecodeError>(i)) << "\": {\"downlink\": "
       << r.downlink_decode_errors[i] << ", \"reply\": " << r.uplink_decode_errors[i] << "}";
  }
  os << "},\n  \"runs\": " << r.runs << ",\n  \"other_run\": " << r.other_run << ",\n  \"frames_sent\": "
     << c.frames_sent << ",\n  \"on_time\": " << c.on_time << ",\n  \"late\": " << c.late << ",\n  \"lost\": " << c.lost
     << ",\n  \"outstanding\": " << c.outstanding << ",\n  \"duplicate\": " << c.duplicate
     << ",\n  \"out_of_order\": " << c.out_of_order << ",\n  \"after_loss\": " << c.after_loss
     << ",\n  \"unknown\": " << c.unknown << ",\n  \"reboots\": " << c.reboots << ",\n  \"jitter_ns\": " << r.jitter_ns
     << ",\n  \"rtt\": " << LatencyJson(r.rtt) << ",\n  \"fc_time\": " << LatencyJson(r.fc_time) << ",\n  \"network\": "
     << LatencyJson(r.network) << ",\n  \"span_s\": " << r.span_s << "\n}\n";
  return os.str();
}

}  // namespace xvert::hil
