#include "soak_summary.hpp"

#include <cinttypes>
#include <cstdio>

namespace xvert::hil {

SoakSummary::SoakSummary(const ServerOptions& o, std::int64_t start_ns)
    : jsonl_path_(o.summary_every_s > 0.0 ? o.summary_jsonl_path : std::string()),
      period_ns_(static_cast<std::int64_t>(o.summary_every_s * 1e9)),
      next_ns_(start_ns + period_ns_) {
  lines_.Start(start_ns);
}

bool SoakSummary::Open(std::string* error) { return lines_.Open(jsonl_path_, error); }

void SoakSummary::Close() { lines_.Close(); }

bool SoakSummary::Due(std::int64_t now_ns) {
  if (period_ns_ <= 0 || now_ns < next_ns_) return false;
  next_ns_ += period_ns_;  // on the grid from the start: windows of equal length
  if (next_ns_ <= now_ns) next_ns_ = now_ns + period_ns_;
  return true;
}

void SoakSummary::Write(bool final_window, std::int64_t now_ns, const SoakTotals& t) {
  const rt::LatencySummary w = rtt_window_.Summary();
  const LinkCounters& l = t.link;
  const rt::SoakCount counts[] = {
      {"frames_taken", &t.frames_taken},     {"frames_missed", &t.frames_missed},
      {"frames_sent", &l.frames_sent},       {"on_time", &l.on_time},
      {"late", &l.late},                     {"lost", &l.lost},
      {"duplicate", &l.duplicate},           {"out_of_order", &l.out_of_order},
      {"after_loss", &l.after_loss},         {"unknown", &l.unknown},
      {"reboots", &l.reboots},               {"commands_published", &t.commands_published},
      {"log_rows", &t.log_rows},             {"log_dropped", &t.log_dropped},
  };
  const rt::SoakDistribution dists[] = {{"rtt", w, t.rtt}};
  const rt::SoakNumber head[] = {{"jitter_ns", t.jitter_ns}, {"log_rotations", double(t.log_rotations)}};
  const rt::SoakNumber total_only[] = {{"outstanding", double(l.outstanding)}};
  const std::uint64_t index = lines_.index();
  const double window_s = lines_.window_s(now_ns);
  lines_.Write(final_window, now_ns, counts, dists, head, total_only);
  PrintLine(final_window, index, window_s, t, w);
  previous_ = t;
  rtt_window_.Reset();
}

void SoakSummary::PrintLine(bool final_window, std::uint64_t index, double window_s, const SoakTotals& t,
                            const rt::LatencySummary& w) const {
  const rt::LatencySummary& a = t.rtt;
  const LinkCounters& c = t.link;
  const LinkCounters& p = previous_.link;
  std::fprintf(stderr,
               "[hil] summary %" PRIu64 "%s: %.0f s, frames %" PRIu64 " (total %" PRIu64 "): on time %" PRIu64
               " late %" PRIu64 " lost %" PRIu64 " (total answered %" PRIu64 " + lost %" PRIu64 " + outstanding %" PRIu64
               " of %" PRIu64 ") | rtt [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | "
               "jitter %.1f us | RSS %.1f MiB\n",
               index, final_window ? " (final)" : "", window_s, c.frames_sent - p.frames_sent, c.frames_sent,
               c.on_time - p.on_time, c.late - p.late, c.lost - p.lost, c.on_time + c.late, c.lost, c.outstanding,
               c.frames_sent, double(w.p50_ns) * 1e-3, double(w.p99_ns) * 1e-3, double(w.p999_ns) * 1e-3,
               double(w.max_ns) * 1e-3, double(a.p99_ns) * 1e-3, double(a.max_ns) * 1e-3, t.jitter_ns * 1e-3,
               double(lines_.memory().rss_kib) / 1024.0);
}

}  // namespace xvert::hil
