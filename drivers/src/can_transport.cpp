#include "xvert/link/can_transport.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace xvert::link {

namespace {

std::int64_t Now(clockid_t c) {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

bool CanSocketsAvailable(std::string* why) {
  const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    if (why) *why = Errno("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
    return false;
  }
  close(fd);
  return true;
}

std::unique_ptr<CanTransport> CanTransport::Open(const CanConfig& c, std::string* error) {
  auto fail = [&](const std::string& msg, int fd) -> std::unique_ptr<CanTransport> {
    if (error) *error = "CAN " + c.interface + ": " + msg;
    if (fd >= 0) close(fd);
    return nullptr;
  };
  if ((c.base_id & 1u) != 0 || c.base_id > kCanSffMask - 1) return fail("base_id must be even and below 0x7FF", -1);
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return fail(Errno("socket"), -1);
  ifreq ifr{};
  if (c.interface.size() >= sizeof ifr.ifr_name) return fail("interface name too long", fd);
  std::strncpy(ifr.ifr_name, c.interface.c_str(), sizeof ifr.ifr_name - 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail(Errno("SIOCGIFINDEX"), fd);
  // Only the rig's two standard identifiers, data frames only.
  can_filter filter{};
  filter.can_id = c.base_id;
  filter.can_mask = kCanRigFilterMask | CAN_EFF_FLAG | CAN_RTR_FLAG;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter) < 0) return fail(Errno("CAN_RAW_FILTER"), fd);
  if (c.fd) {
    const int on = 1;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) return fail(Errno("CAN_RAW_FD_FRAMES"), fd);
  }
  if (c.kernel_timestamps) {
    const int on = 1;
    if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) return fail(Errno("SO_TIMESTAMPNS"), fd);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return fail(Errno("bind"), fd);
  return std::unique_ptr<CanTransport>(new CanTransport(fd, c));
}

CanTransport::~CanTransport() {
  if (fd_ >= 0) close(fd_);
}

bool CanTransport::Send(const CanFrame& f) {
  canfd_frame frame{};
  frame.can_id = f.id & kCanSffMask;
  frame.len = f.len;
  std::memcpy(frame.data, f.data, f.len);
  ssize_t n;
  if (f.fd) {
    frame.flags = CANFD_BRS;
    n = write(fd_, &frame, CANFD_MTU);
  } else {
    n = write(fd_, &frame, CAN_MTU);  // a can_frame is the head of a canfd_frame
  }
  if (n < 0) {
    last_send_errno_.store(errno, std::memory_order_relaxed);
    send_failed_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  sent_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

bool CanTransport::Receive(CanFrame* f, std::int64_t* rx_mono_ns, bool* kernel_timestamp) {
  canfd_frame frame{};
  iovec iov{&frame, sizeof frame};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
  const std::int64_t mono = Now(CLOCK_MONOTONIC);
  const std::int64_t real = Now(CLOCK_REALTIME);
  if (n < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) receive_errors_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
    receive_errors_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  f->fd = n == static_cast<ssize_t>(CANFD_MTU);
  f->id = frame.can_id & kCanSffMask;
  f->len = frame.len > 64 ? 64 : frame.len;
  std::memcpy(f->data, frame.data, f->len);
  *rx_mono_ns = mono;
  if (kernel_timestamp != nullptr) *kernel_timestamp = false;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      // The stamp is on CLOCK_REALTIME: move it onto the monotonic clock.
      const std::int64_t stamp = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      const std::int64_t converted = stamp - (real - mono);
      if (converted <= mono) {
        *rx_mono_ns = converted;
        if (kernel_timestamp != nullptr) *kernel_timestamp = true;
      }
    }
  }
  received_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

bool CanTransport::WaitReadable(std::int64_t timeout_ns) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = timeout_ns < 0 ? -1 : static_cast<int>((timeout_ns + 999'999) / 1'000'000);
  return poll(&p, 1, ms) > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace xvert::link
