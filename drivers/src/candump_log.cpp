// candump log format: see candump_log.hpp and drivers/PROTOCOL.md, "Logging and replay".
#include "xvert/link/candump_log.hpp"

#include <cinttypes>
#include <cstring>
#include <utility>

namespace xvert::link {
namespace {

constexpr std::int64_t kNsPerS = 1000000000;
constexpr std::int64_t kNsPerUs = 1000;

bool IsSpace(char c) { return c == ' ' || c == '\t'; }
bool IsEol(char c) { return c == '\n' || c == '\r'; }

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool Fail(std::string* error, std::string msg) {
  if (error != nullptr) *error = std::move(msg);
  return false;
}

std::string Quote(std::string_view s) {
  std::string q;
  q.reserve(s.size() + 2);
  q.push_back('\'');
  q.append(s);
  q.push_back('\'');
  return q;
}

}  // namespace

std::size_t FormatCandumpLine(const CanFrame& f, std::int64_t realtime_ns, std::string_view iface, char* buf,
                              std::size_t cap, std::uint8_t fd_flags) {
  if (realtime_ns < 0 || iface.empty() || fd_flags > 0xFu) return 0;
  for (char c : iface) {
    if (IsSpace(c) || IsEol(c)) return 0;
  }
  const bool eff = (f.id & kCanEffFlag) != 0;
  const std::uint32_t raw = f.id & ~kCanEffFlag;
  if (raw > (eff ? kCanEffMask : kCanSffMask)) return 0;
  if (f.fd ? !IsValidCanFdLen(f.len) : f.len > kCanClassicFrameLen) return 0;
  if (cap < CandumpLineMax(iface.size())) return 0;

  const auto sec = static_cast<std::uint64_t>(realtime_ns / kNsPerS);
  const auto usec = static_cast<std::uint64_t>((realtime_ns % kNsPerS) / kNsPerUs);
  int n = std::snprintf(buf, cap, "(%010" PRIu64 ".%06" PRIu64 ") %.*s ", sec, usec, static_cast<int>(iface.size()),
                        iface.data());
  if (n < 0) return 0;
  auto pos = static_cast<std::size_t>(n);
  n = std::snprintf(buf + pos, cap - pos, eff ? "%08" PRIX32 : "%03" PRIX32, raw);
  if (n < 0) return 0;
  pos += static_cast<std::size_t>(n);
  static constexpr char kHex[] = "0123456789ABCDEF";
  buf[pos++] = '#';
  if (f.fd) {
    buf[pos++] = '#';
    buf[pos++] = kHex[fd_flags];
  }
  for (std::size_t i = 0; i < f.len; ++i) {
    buf[pos++] = kHex[f.data[i] >> 4];
    buf[pos++] = kHex[f.data[i] & 0xFu];
  }
  buf[pos++] = '\n';
  buf[pos] = '\0';
  return pos;
}

CandumpLogWriter::CandumpLogWriter(std::FILE* file, std::string iface) : file_(file), iface_(std::move(iface)) {}

bool CandumpLogWriter::Write(const CanFrame& f, std::int64_t realtime_ns) {
  char line[CandumpLineMax(16)];
  if (file_ == nullptr || iface_.size() > 16) return false;
  const std::size_t n = FormatCandumpLine(f, realtime_ns, iface_, line, sizeof line);
  if (n == 0 || std::fwrite(line, 1, n, file_) != n) return false;
  ++lines_written_;
  return true;
}

bool ParseCandumpLine(std::string_view line, CanFrame* frame, std::int64_t* realtime_ns, std::string* iface,
                      std::string* error, std::uint8_t* fd_flags) {
  while (!line.empty() && IsEol(line.back())) line.remove_suffix(1);
  std::size_t p = 0;
  const auto at_end = [&] { return p >= line.size(); };

  // (seconds.microseconds)
  if (at_end() || line[p] != '(') return Fail(error, "expected '(' opening the timestamp at column 1");
  ++p;
  std::int64_t sec = 0;
  std::size_t digits = 0;
  while (!at_end() && line[p] >= '0' && line[p] <= '9') {
    if (++digits > 12) return Fail(error, "timestamp seconds have more than 12 digits");
    sec = sec * 10 + (line[p] - '0');
    ++p;
  }
  if (digits == 0) return Fail(error, "timestamp has no seconds digits");
  if (at_end() || line[p] != '.') return Fail(error, "timestamp lacks the '.' before the microseconds");
  ++p;
  std::int64_t usec = 0;
  digits = 0;
  while (!at_end() && line[p] >= '0' && line[p] <= '9') {
    usec = usec * 10 + (line[p] - '0');
    ++p;
    ++digits;
  }
  if (digits != 6) return Fail(error, "timestamp must have exactly 6 decimals, has " + std::to_string(digits));
  if (at_end() || line[p] != ')') return Fail(error, "expected ')' closing the timestamp");
  ++p;

  // interface
  if (at_end() || !IsSpace(line[p])) return Fail(error, "expected a space after the timestamp");
  while (!at_end() && IsSpace(line[p])) ++p;
  const std::size_t iface_begin = p;
  while (!at_end() && !IsSpace(line[p])) ++p;
  if (p == iface_begin) return Fail(error, "missing interface name");
  const std::string_view ifname = line.substr(iface_begin, p - iface_begin);
  if (at_end()) return Fail(error, "missing CAN frame after interface " + Quote(ifname));
  while (!at_end() && IsSpace(line[p])) ++p;

  // frame token, then an optional direction marker
  const std::size_t tok_begin = p;
  while (!at_end() && !IsSpace(line[p])) ++p;
  const std::string_view tok = line.substr(tok_begin, p - tok_begin);
  while (!at_end() && IsSpace(line[p])) ++p;
  if (!at_end()) {
    const std::string_view rest = line.substr(p);
    if (rest != "R" && rest != "T") return Fail(error, "unexpected text after the frame: " + Quote(rest));
  }
  if (tok.empty()) return Fail(error, "missing CAN frame after interface " + Quote(ifname));

  const std::size_t hash = tok.find('#');
  if (hash == std::string_view::npos) return Fail(error, "frame " + Quote(tok) + " has no '#' after the id");
  const std::string_view id_text = tok.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return Fail(error, "id " + Quote(id_text) + " must have 3 (standard) or 8 (extended) hex digits");
  }
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = HexValue(c);
    if (v < 0) return Fail(error, "id " + Quote(id_text) + " is not hex");
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  CanFrame f{};
  if (id_text.size() == 3) {
    if (id > kCanSffMask) return Fail(error, "standard id " + Quote(id_text) + " exceeds 7FF");
    f.id = id;
  } else {
    if (id > kCanEffMask) return Fail(error, "extended id " + Quote(id_text) + " has error/flag bits above 1FFFFFFF (error frames unsupported)");
    f.id = id | kCanEffFlag;
  }

  std::size_t q = hash + 1;
  std::uint8_t flags = 0;
  if (q < tok.size() && tok[q] == '#') {
    f.fd = true;
    ++q;
    if (q >= tok.size() || HexValue(tok[q]) < 0) return Fail(error, "CAN FD frame " + Quote(tok) + " lacks the flags nibble after '##'");
    flags = static_cast<std::uint8_t>(HexValue(tok[q]));
    ++q;
  } else if (q < tok.size() && (tok[q] == 'R' || tok[q] == 'r')) {
    return Fail(error, "remote (RTR) frame " + Quote(tok) + " is not supported");
  }
  const std::size_t max_len = f.fd ? kCanFdFrameLen : kCanClassicFrameLen;
  std::size_t len = 0;
  while (q < tok.size()) {
    if (tok[q] == '.') {
      ++q;
      continue;
    }
    if (tok[q] == '_') return Fail(error, "frame " + Quote(tok) + ": the '_' DLC suffix (len8_dlc) is not supported");
    const int hi = HexValue(tok[q]);
    if (hi < 0) return Fail(error, "frame " + Quote(tok) + ": data character " + Quote(tok.substr(q, 1)) + " is not hex");
    if (q + 1 >= tok.size()) return Fail(error, "frame " + Quote(tok) + ": odd number of data hex digits");
    const int lo = HexValue(tok[q + 1]);
    if (lo < 0) return Fail(error, "frame " + Quote(tok) + ": data character " + Quote(tok.substr(q + 1, 1)) + " is not hex");
    if (len == max_len) {
      return Fail(error, "frame " + Quote(tok) + ": more than " + std::to_string(max_len) + " data bytes");
    }
    f.data[len++] = static_cast<std::uint8_t>((hi << 4) | lo);
    q += 2;
  }
  if (f.fd && !IsValidCanFdLen(len)) {
    return Fail(error, "CAN FD frame " + Quote(tok) + ": " + std::to_string(len) + " bytes is not a valid CAN FD length");
  }
  f.len = static_cast<std::uint8_t>(len);

  if (frame != nullptr) *frame = f;
  if (realtime_ns != nullptr) *realtime_ns = sec * kNsPerS + usec * kNsPerUs;
  if (iface != nullptr) iface->assign(ifname);
  if (fd_flags != nullptr) *fd_flags = flags;
  return true;
}

}  // namespace xvert::link
