#include "soak_summary.hpp"

#include <cinttypes>
#include <sstream>

#include "xvert/hil/report_text.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::hil {

namespace {

// The counts of c since b, as JSON members (b all zero: the whole run's).
std::string CountsJson(const SoakTotals& c, const SoakTotals& b) {
  const LinkCounters& l = c.link;
  const LinkCounters& k = b.link;
  std::ostringstream os;
  os << "\"frames_taken\": " << c.frames_taken - b.frames_taken << ", \"frames_missed\": "
     << c.frames_missed - b.frames_missed << ", \"frames_sent\": " << l.frames_sent - k.frames_sent
     << ", \"on_time\": " << l.on_time - k.on_time << ", \"late\": " << l.late - k.late << ", \"lost\": "
     << l.lost - k.lost << ", \"duplicate\": " << l.duplicate - k.duplicate << ", \"out_of_order\": "
     << l.out_of_order - k.out_of_order << ", \"after_loss\": " << l.after_loss - k.after_loss << ", \"unknown\": "
     << l.unknown - k.unknown << ", \"reboots\": " << l.reboots - k.reboots << ", \"commands_published\": "
     << c.commands_published - b.commands_published << ", \"log_rows\": " << c.log_rows - b.log_rows
     << ", \"log_dropped\": " << c.log_dropped - b.log_dropped;
  return os.str();
}

}  // namespace

SoakSummary::SoakSummary(const ServerOptions& o, std::int64_t start_ns)
    : jsonl_path_(o.summary_every_s > 0.0 ? o.summary_jsonl_path : std::string()),
      period_ns_(static_cast<std::int64_t>(o.summary_every_s * 1e9)),
      start_ns_(start_ns),
      next_ns_(start_ns + period_ns_),
      last_ns_(start_ns) {}

bool SoakSummary::Open(std::string* error) {
  if (jsonl_path_.empty()) return true;
  jsonl_ = std::fopen(jsonl_path_.c_str(), "w");
  if (!jsonl_) {
    *error = jsonl_path_ + ": cannot open for writing";
    return false;
  }
  return true;
}

void SoakSummary::Close() {
  if (jsonl_) std::fclose(jsonl_);
  jsonl_ = nullptr;
}

bool SoakSummary::Due(std::int64_t now_ns) {
  if (period_ns_ <= 0 || now_ns < next_ns_) return false;
  next_ns_ += period_ns_;  // on the grid from the start: windows of equal length
  if (next_ns_ <= now_ns) next_ns_ = now_ns + period_ns_;
  return true;
}

void SoakSummary::Write(bool final_window, std::int64_t now_ns, const SoakTotals& t) {
  const rt::LatencySummary w = rtt_window_.Summary();
  const rt::LatencySummary& a = t.rtt;
  const rt::ProcessMemory mem = rt::ReadProcessMemory();
  const LinkCounters& c = t.link;
  const LinkCounters& p = previous_.link;
  std::fprintf(stderr,
               "[hil] summary %" PRIu64 "%s: %.0f s, frames %" PRIu64 " (total %" PRIu64 "): on time %" PRIu64
               " late %" PRIu64 " lost %" PRIu64 " (total answered %" PRIu64 " + lost %" PRIu64 " + outstanding %" PRIu64
               " of %" PRIu64 ") | rtt [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | "
               "jitter %.1f us | RSS %.1f MiB\n",
               written_, final_window ? " (final)" : "", double(now_ns - last_ns_) * 1e-9,
               c.frames_sent - p.frames_sent, c.frames_sent, c.on_time - p.on_time, c.late - p.late, c.lost - p.lost,
               c.on_time + c.late, c.lost, c.outstanding, c.frames_sent, double(w.p50_ns) * 1e-3,
               double(w.p99_ns) * 1e-3, double(w.p999_ns) * 1e-3, double(w.max_ns) * 1e-3, double(a.p99_ns) * 1e-3,
               double(a.max_ns) * 1e-3, t.jitter_ns * 1e-3, double(mem.rss_kib) / 1024.0);
  if (jsonl_) WriteJson(final_window, now_ns, t, w, mem);
  ++written_;
  last_ns_ = now_ns;
  previous_ = t;
  rtt_window_.Reset();
}

void SoakSummary::WriteJson(bool final_window, std::int64_t now_ns, const SoakTotals& t,
                            const rt::LatencySummary& w, const rt::ProcessMemory& mem) {
  std::ostringstream os;
  os.precision(9);
  os << "{\"process\": \"hil_server\", \"type\": \"summary\", \"index\": " << written_
     << ", \"final\": " << (final_window ? "true" : "false") << ", \"unix_s\": " << std::fixed
     << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
     << ", \"elapsed_s\": " << double(now_ns - start_ns_) * 1e-9 << ", \"window_s\": "
     << double(now_ns - last_ns_) * 1e-9 << ", \"rss_kib\": " << mem.rss_kib << ", \"hwm_kib\": " << mem.hwm_kib
     << ", \"jitter_ns\": " << t.jitter_ns << ", \"log_rotations\": " << t.log_rotations
     << ", \"window\": {" << CountsJson(t, previous_) << ", \"rtt\": " << LatencyJson(w) << "}, \"total\": {"
     << CountsJson(t, SoakTotals{}) << ", \"outstanding\": " << t.link.outstanding << ", \"rtt\": " << LatencyJson(t.rtt)
     << "}}\n";
  std::fputs(os.str().c_str(), jsonl_);
  std::fflush(jsonl_);
}

}  // namespace xvert::hil
