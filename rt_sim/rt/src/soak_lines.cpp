#include "xvert/rt/soak_lines.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstdarg>
#include <cstring>

#include "xvert/rt/clock.hpp"
#include "xvert/rt/latency_json.hpp"

namespace xvert::rt {

bool SoakLines::Open(const std::string& path, std::string* error, char* buffer, std::size_t size) {
  if (path.empty()) return true;
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    *error = path + ": cannot open for writing";
    return false;
  }
  if (buffer != nullptr) std::setvbuf(file_, buffer, _IOFBF, size);
  return true;
}

void SoakLines::Close() {
  if (file_ != nullptr) std::fclose(file_);
  file_ = nullptr;
}

bool SoakLines::Append(const char* format, ...) {
  if (used_ >= sizeof line_) return false;
  std::va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(line_ + used_, sizeof line_ - used_, format, args);
  va_end(args);
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof line_ - used_) {
    used_ = sizeof line_;
    return false;
  }
  used_ += static_cast<std::size_t>(n);
  return true;
}

bool SoakLines::AppendCounts(std::span<const SoakCount> counts, bool window) {
  int k = 0;  // the counter's position in previous_
  bool ok = true;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const SoakCount& c = counts[i];
    ok = ok && Append("%s\"%s\": %s", i ? ", " : "", c.name, c.n > 1 ? "[" : "");
    for (int j = 0; j < c.n; ++j, ++k) {
      const std::uint64_t v = c.values[j] - (window ? previous_[k] : 0);
      ok = ok && Append("%s%" PRIu64, j ? ", " : "", v);
    }
    if (c.n > 1) ok = ok && Append("]");
  }
  return ok;
}

bool SoakLines::Write(bool final_window, std::int64_t now_ns, std::span<const SoakCount> counts,
                      std::span<const SoakDistribution> dists, std::span<const SoakNumber> head,
                      std::span<const SoakNumber> total_only, const char* tail) {
  int counters = 0;
  for (const SoakCount& c : counts) counters += c.n;
  if (counters > kMaxCounters) return false;
  memory_ = ReadProcessMemory();
  used_ = 0;
  bool ok = Append("{\"process\": \"%s\", \"type\": \"summary\", \"index\": %" PRIu64
                   ", \"final\": %s, \"unix_s\": %.3f, \"elapsed_s\": %.9g, \"window_s\": %.9g, \"rss_kib\": %" PRId64
                   ", \"hwm_kib\": %" PRId64,
                   process_, index_, final_window ? "true" : "false", static_cast<double>(RealtimeNs()) * 1e-9,
                   static_cast<double>(now_ns - t0_ns_) * 1e-9, window_s(now_ns), memory_.rss_kib,
                   memory_.hwm_kib);
  for (const SoakNumber& h : head) ok = ok && Append(", \"%s\": %.17g", h.name, h.value);
  char dist[256];
  for (int side = 0; side < 2; ++side) {
    const bool window = side == 0;
    ok = ok && Append(", \"%s\": {", window ? "window" : "total") && AppendCounts(counts, window);
    if (!window) {
      for (const SoakNumber& t : total_only) ok = ok && Append(", \"%s\": %.17g", t.name, t.value);
    }
    for (const SoakDistribution& d : dists) {
      FormatLatencyJson(dist, sizeof dist, window ? d.window : d.total);
      ok = ok && Append(", \"%s\": %s", d.name, dist);
    }
    ok = ok && Append("}");
  }
  if (tail != nullptr) ok = ok && Append(", %s", tail);
  ok = ok && Append("}\n");
  if (!ok) return false;
  Put(line_, used_);
  int k = 0;
  for (const SoakCount& c : counts) {
    for (int j = 0; j < c.n; ++j) previous_[k++] = c.values[j];
  }
  ++index_;
  last_ns_ = now_ns;
  return true;
}

void SoakLines::Put(const char* line, std::size_t length) {
  if (file_ == nullptr) return;
  const bool ok = std::fwrite(line, 1, length, file_) == length && std::fflush(file_) == 0;
  if (ok) return;
  if (++lines_lost_ == 1) {
    std::fprintf(stderr, "[%s] soak summaries: LINES ARE BEING LOST: %s\n", process_, std::strerror(errno));
  }
  std::clearerr(file_);
}

}  // namespace xvert::rt
