// candump log replay: see candump_replay.hpp.
#include "xvert/link/candump_replay.hpp"

#include <utility>

#include "xvert/link/candump_log.hpp"

namespace xvert::link {

CandumpReplay::CandumpReplay(std::istream& in, std::string name, std::string iface)
    : in_(in), name_(std::move(name)), iface_(std::move(iface)) {}

bool CandumpReplay::Next(Entry* e) {
  while (std::getline(in_, line_buf_)) {
    ++lines_;
    std::size_t p = 0;
    while (p < line_buf_.size() && (line_buf_[p] == ' ' || line_buf_[p] == '\t' || line_buf_[p] == '\r')) ++p;
    if (p == line_buf_.size() || line_buf_[p] == '#') continue;
    std::string why;
    if (!ParseCandumpLine(line_buf_, &e->frame, &e->realtime_ns, &e->iface, &why)) {
      ++bad_lines_;
      if (errors_.size() < kMaxErrors) errors_.push_back(name_ + ":" + std::to_string(lines_) + ": " + why);
      continue;
    }
    if (!iface_.empty() && e->iface != iface_) {
      ++other_iface_;
      continue;
    }
    if (frames_ > 0 && e->realtime_ns < last_ns_) ++time_back_;
    last_ns_ = e->realtime_ns;
    e->line = lines_;
    ++frames_;
    return true;
  }
  return false;
}

}  // namespace xvert::link
