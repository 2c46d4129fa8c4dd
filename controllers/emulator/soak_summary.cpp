#include "soak_summary.hpp"

#include <cstdio>

#include "xvert/rt/clock.hpp"

namespace xvert::emulator {
namespace {

unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }

}  // namespace

bool SoakSummary::Open(const std::string& path, char* buffer, std::size_t size) {
  std::string error;
  return lines_.Open(path, &error, buffer, size);
}

void SoakSummary::Write(const EmulatedFc& fc, bool final_window) {
  const std::int64_t now = rt::MonotonicNs();
  const EmulatedFc::Stats& s = fc.stats();
  const rt::LatencySummary w = s.proc_window_ns.Summary(), a = s.proc_ns.Summary();
  const std::uint64_t dropped = s.drops_total();
  const rt::SoakCount counts[] = {
      {"datagrams", &s.datagrams}, {"valid", &s.valid},          {"replies", &s.replies},
      {"dropped", &dropped},       {"send_failed", &s.send_failed}, {"boots", &s.boots},
  };
  const rt::SoakDistribution dists[] = {{"proc", w, a}};
  const std::uint64_t index = lines_.index();
  const double window_s = lines_.window_s(now);
  lines_.Write(final_window, now, counts, dists);
  std::fprintf(stderr,
               "[fc] summary %llu%s: %.0f s, datagrams %llu (total %llu), replies %llu (total %llu), dropped %llu, "
               "send failed %llu | proc [us] window p50 %.1f p99 %.1f max %.1f, total p99 %.1f max %.1f | RSS %.1f MiB\n",
               U(index), final_window ? " (final)" : "", window_s, U(s.datagrams - datagrams_), U(s.datagrams),
               U(s.replies - replies_), U(s.replies), U(dropped - dropped_), U(s.send_failed - send_failed_),
               static_cast<double>(w.p50_ns) * 1e-3, static_cast<double>(w.p99_ns) * 1e-3,
               static_cast<double>(w.max_ns) * 1e-3, static_cast<double>(a.p99_ns) * 1e-3,
               static_cast<double>(a.max_ns) * 1e-3, static_cast<double>(lines_.memory().rss_kib) / 1024.0);
  datagrams_ = s.datagrams;
  replies_ = s.replies;
  dropped_ = dropped;
  send_failed_ = s.send_failed;
}

}  // namespace xvert::emulator
