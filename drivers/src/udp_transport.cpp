#include "xvert/link/udp_transport.hpp"

#include <arpa/inet.h>

#include <cstdlib>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>

namespace xvert::link {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
// Clock-offset sampling in Receive (see the header): a MONOTONIC, REALTIME,
// MONOTONIC sandwich narrower than this is taken at once (two vDSO reads
// take 20-100 ns); otherwise up to kOffsetTries and the narrowest wins.
constexpr std::int64_t kGoodSandwichNs = 1'000;
constexpr int kOffsetTries = 4;

std::int64_t ReadNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
}

std::uint64_t PackAddress(const sockaddr_in& a) {
  return (static_cast<std::uint64_t>(a.sin_addr.s_addr) << 16) | a.sin_port;
}

sockaddr_in UnpackAddress(std::uint64_t packed) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = static_cast<std::uint32_t>(packed >> 16);
  a.sin_port = static_cast<std::uint16_t>(packed & 0xFFFFu);
  return a;
}

// "a.b.c.d:port" into a caller's buffer; no allocation.
void FormatAddress(std::uint32_t addr_be, std::uint16_t port_be, char* out, std::size_t cap) {
  char ip[INET_ADDRSTRLEN] = {};
  in_addr a{};
  a.s_addr = addr_be;
  inet_ntop(AF_INET, &a, ip, sizeof ip);
  if (port_be == 0) {
    std::snprintf(out, cap, "%s:any", ip);
  } else {
    std::snprintf(out, cap, "%s:%u", ip, static_cast<unsigned>(ntohs(port_be)));
  }
}

void SetError(std::string* error, const std::string& text) {
  if (error != nullptr) *error = text;
}

bool ParseAddress(const std::string& text, std::uint32_t* addr_be) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) return false;
  *addr_be = a.s_addr;
  return true;
}

bool SetIntOption(int fd, int level, int name, int value, const char* what, std::string* error) {
  if (setsockopt(fd, level, name, &value, sizeof value) != 0) {
    SetError(error, std::string("udp: setsockopt ") + what + " " + std::to_string(value) + ": " +
                        std::strerror(errno));
    return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<UdpTransport> UdpTransport::Open(const UdpConfig& config, std::string* error) {
  std::unique_ptr<UdpTransport> t(new UdpTransport());

  std::uint32_t bind_addr_be = 0;
  if (!ParseAddress(config.bind_address, &bind_addr_be)) {
    SetError(error, "udp: bind_address '" + config.bind_address + "' is not an IPv4 dotted quad");
    return nullptr;
  }
  if (!config.peer_address.empty()) {
    if (!ParseAddress(config.peer_address, &t->peer_addr_be_)) {
      SetError(error, "udp: peer_address '" + config.peer_address + "' is not an IPv4 dotted quad");
      return nullptr;
    }
    t->has_peer_address_ = true;
    t->peer_port_be_ = htons(config.peer_port);
  } else if (config.peer_port != 0) {
    SetError(error, "udp: peer_port " + std::to_string(config.peer_port) + " given without peer_address");
    return nullptr;
  }
  if (config.dscp > 63 || config.dscp < -1) {
    SetError(error, "udp: dscp " + std::to_string(config.dscp) + " out of range 0..63 (-1: default)");
    return nullptr;
  }
  if (config.socket_priority < -1) {
    SetError(error, "udp: socket_priority " + std::to_string(config.socket_priority) + " out of range (-1: default)");
    return nullptr;
  }
  if (config.rcvbuf_bytes < 0 || config.sndbuf_bytes < 0) {
    SetError(error, "udp: rcvbuf_bytes/sndbuf_bytes must be >= 0 (0: default)");
    return nullptr;
  }

  t->fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (t->fd_ < 0) {
    SetError(error, std::string("udp: socket: ") + std::strerror(errno));
    return nullptr;
  }
  const int fd = t->fd_;
  if (config.dscp >= 0 && !SetIntOption(fd, IPPROTO_IP, IP_TOS, config.dscp << 2, "IP_TOS", error)) return nullptr;
  if (config.socket_priority >= 0 &&
      !SetIntOption(fd, SOL_SOCKET, SO_PRIORITY, config.socket_priority, "SO_PRIORITY", error)) {
    return nullptr;
  }
  if (config.rcvbuf_bytes > 0 && !SetIntOption(fd, SOL_SOCKET, SO_RCVBUF, config.rcvbuf_bytes, "SO_RCVBUF", error)) {
    return nullptr;
  }
  if (config.sndbuf_bytes > 0 && !SetIntOption(fd, SOL_SOCKET, SO_SNDBUF, config.sndbuf_bytes, "SO_SNDBUF", error)) {
    return nullptr;
  }
  if (config.kernel_timestamps) {
    if (!SetIntOption(fd, SOL_SOCKET, SO_TIMESTAMPNS, 1, "SO_TIMESTAMPNS", error)) return nullptr;
    t->kernel_timestamps_ = true;
  }
  // Kernel drop counting is informative only: a kernel without it still
  // gives a working transport (kernel_dropped stays 0).
  const int one = 1;
  (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);

  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = bind_addr_be;
  local.sin_port = htons(config.bind_port);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    SetError(error, "udp: bind " + config.bind_address + ":" + std::to_string(config.bind_port) + ": " +
                        std::strerror(errno));
    return nullptr;
  }
  socklen_t len = sizeof local;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len) != 0) {
    SetError(error, std::string("udp: getsockname: ") + std::strerror(errno));
    return nullptr;
  }
  t->local_port_ = ntohs(local.sin_port);
  t->local_addr_be_ = local.sin_addr.s_addr;
  if (t->has_peer_address_ && t->peer_port_be_ != 0) {
    sockaddr_in peer{};
    peer.sin_family = AF_INET;
    peer.sin_addr.s_addr = t->peer_addr_be_;
    peer.sin_port = t->peer_port_be_;
    t->reply_to_.store(PackAddress(peer), std::memory_order_relaxed);
  }
  return t;
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) close(fd_);
}

bool UdpTransport::Send(const std::uint8_t* data, std::size_t len) {
  const std::uint64_t packed = reply_to_.load(std::memory_order_relaxed);
  if (packed == 0) {
    send_failed_.fetch_add(1, std::memory_order_relaxed);
    last_send_errno_.store(EDESTADDRREQ, std::memory_order_relaxed);
    return false;
  }
  return SendTo(UnpackAddress(packed), data, len);
}

bool UdpTransport::SendTo(const sockaddr_in& to, const std::uint8_t* data, std::size_t len) {
  for (;;) {
    const ssize_t n = sendto(fd_, data, len, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to),
                             sizeof to);
    if (n >= 0) {
      sent_.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    if (errno == EINTR) continue;
    last_send_errno_.store(errno, std::memory_order_relaxed);
    send_failed_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
}

bool UdpTransport::Accepts(const sockaddr_in& source) const {
  if (!has_peer_address_) return true;
  if (source.sin_addr.s_addr != peer_addr_be_) return false;
  return peer_port_be_ == 0 || source.sin_port == peer_port_be_;
}

void UdpTransport::NoteReject(const sockaddr_in& source, std::size_t wire_len) {
  const std::uint64_t key = PackAddress(source);
  for (std::size_t i = 0; i < remembered_count_; ++i) {
    if (remembered_rejects_[i] == key) return;  // described already
  }
  const bool remembered = remembered_count_ < kRememberedRejects;
  if (remembered) {
    remembered_rejects_[remembered_count_++] = key;
  } else if (notes_count_ > kRememberedRejects) {
    return;  // the overflow note was written: further new sources are counted only
  }
  RejectNote& n = notes_[notes_count_++];
  FormatAddress(source.sin_addr.s_addr, source.sin_port, n.source, sizeof n.source);
  FormatAddress(peer_addr_be_, peer_port_be_, n.expected, sizeof n.expected);
  n.wire_len = wire_len;
  n.overflow = !remembered;
  char local[32];
  FormatAddress(local_addr_be_, htons(local_port_), local, sizeof local);
  std::snprintf(last_reject_, sizeof last_reject_, "udp %s: rejected %zu-byte datagram from %s (expected %s)", local,
                wire_len, n.source, n.expected);
}

bool UdpTransport::TakeRejectNote(RejectNote* out) {
  if (notes_taken_ >= notes_count_) return false;
  *out = notes_[notes_taken_++];
  return true;
}

bool UdpTransport::Receive(std::uint8_t* buf, std::size_t cap, Datagram* out) {
  // Room for SCM_TIMESTAMPNS (a timespec) and SO_RXQ_OVFL (a u32), with
  // margin; aligned as cmsghdr requires.
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
  for (;;) {
    sockaddr_in source{};
    iovec iov{};
    iov.iov_base = buf;
    iov.iov_len = cap;
    msghdr msg{};
    msg.msg_name = &source;
    msg.msg_namelen = sizeof source;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    // MSG_TRUNC in flags: the return value is the datagram's real length.
    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) receive_errors_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    // CLOCK_MONOTONIC right after the return, then the REALTIME - MONOTONIC
    // offset from the tightest of up to kOffsetTries read sandwiches (a
    // preemption inside one widens it; the error is half its width).
    const std::int64_t mono_first = ReadNs(CLOCK_MONOTONIC);
    std::int64_t offset = 0;
    std::int64_t best_gap = std::numeric_limits<std::int64_t>::max();
    std::int64_t mono_before = mono_first;
    for (int attempt = 0; kernel_timestamps_ && attempt < kOffsetTries; ++attempt) {
      const std::int64_t real_now = ReadNs(CLOCK_REALTIME);
      const std::int64_t mono_after = ReadNs(CLOCK_MONOTONIC);
      const std::int64_t gap = mono_after - mono_before;
      if (gap < best_gap) {
        best_gap = gap;
        offset = real_now - (mono_before + gap / 2);
      }
      if (gap <= kGoodSandwichNs) break;
      mono_before = mono_after;
    }

    bool have_stamp = false;
    timespec stamp{};
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        have_stamp = true;
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t total = 0;
        std::memcpy(&total, CMSG_DATA(c), sizeof total);
        kernel_dropped_.fetch_add(static_cast<std::uint32_t>(total - last_ovfl_), std::memory_order_relaxed);
        last_ovfl_ = total;
      }
    }

    const std::size_t wire_len = static_cast<std::size_t>(n);
    if (!Accepts(source)) {
      rejected_source_.fetch_add(1, std::memory_order_relaxed);
      NoteReject(source, wire_len);
      continue;
    }
    if (!has_peer_address_ || peer_port_be_ == 0) {
      reply_to_.store(PackAddress(source), std::memory_order_relaxed);
    }

    out->wire_len = wire_len;
    out->truncated = (msg.msg_flags & MSG_TRUNC) != 0 || wire_len > cap;
    out->len = wire_len < cap ? wire_len : cap;
    out->source = source;
    out->kernel_timestamp = kernel_timestamps_ && have_stamp;
    out->returned_mono_ns = mono_first;
    if (out->kernel_timestamp) {
      const std::int64_t stamp_real = static_cast<std::int64_t>(stamp.tv_sec) * kNsPerS + stamp.tv_nsec;
      const std::int64_t mono = stamp_real - offset;
      out->rx_mono_ns = mono < mono_first ? mono : mono_first;  // see the header: never in the future
    } else {
      out->rx_mono_ns = mono_first;
    }
    received_.fetch_add(1, std::memory_order_relaxed);
    if (out->truncated) truncated_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
}

bool UdpTransport::WaitReadable(std::int64_t timeout_ns) {
  pollfd p{};
  p.fd = fd_;
  p.events = POLLIN;
  timespec ts{};
  timespec* tsp = nullptr;
  if (timeout_ns >= 0) {
    ts.tv_sec = static_cast<time_t>(timeout_ns / kNsPerS);
    ts.tv_nsec = static_cast<long>(timeout_ns % kNsPerS);
    tsp = &ts;
  }
  const int r = ppoll(&p, 1, tsp, nullptr);
  return r > 0 && (p.revents & POLLIN) != 0;
}

UdpTransport::Counters UdpTransport::counters() const {
  Counters c;
  c.sent = sent_.load(std::memory_order_relaxed);
  c.send_failed = send_failed_.load(std::memory_order_relaxed);
  c.received = received_.load(std::memory_order_relaxed);
  c.rejected_source = rejected_source_.load(std::memory_order_relaxed);
  c.truncated = truncated_.load(std::memory_order_relaxed);
  c.kernel_dropped = kernel_dropped_.load(std::memory_order_relaxed);
  c.receive_errors = receive_errors_.load(std::memory_order_relaxed);
  return c;
}

std::string UdpTransport::last_reject() const { return std::string(last_reject_); }

bool ParseEndpoint(const std::string& text, std::string* address, std::uint16_t* port, bool allow_zero_port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string addr = text.substr(0, colon);
  in_addr a{};
  if (inet_pton(AF_INET, addr.c_str(), &a) != 1) return false;
  const char* digits = text.c_str() + colon + 1;
  if (*digits == '\0') return false;
  char* end = nullptr;
  const unsigned long p = std::strtoul(digits, &end, 10);
  if (*end != '\0' || p > 65535 || (p == 0 && !allow_zero_port)) return false;
  *address = addr;
  *port = static_cast<std::uint16_t>(p);
  return true;
}

}  // namespace xvert::link
