#include "log_lines.hpp"

namespace xvert::hil {

bool LogLines::WriteTo(std::FILE* out) {
  bool any = false;
  LogLine line;
  while (q_->Pop(&line)) {
    any = true;
    std::fputs(line.text, out);
    std::fputc('\n', out);
    written_.fetch_add(1, std::memory_order_relaxed);
  }
  if (any) std::fflush(out);
  return any;
}

}  // namespace xvert::hil
