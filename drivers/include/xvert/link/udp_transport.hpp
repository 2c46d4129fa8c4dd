// UdpTransport: one non-blocking IPv4 UDP socket bound to a local address and
// talking to one configured peer: the FC link's Ethernet transport.
//
// Peer filtering. Datagrams from any source other than the configured peer
// are read, dropped and counted here (rejected_source), never returned: the
// kernel would filter them itself if the socket were connect()ed, but then
// nobody could count them, and a stray sender on the rig network is exactly
// what the latency report must show (ARCHITECTURE.md, "Bad input").
// The first datagram from each distinct rejected source is described once:
// in last_reject() (the latest such description) and, for a receiver that
// logs each new source, in a note that TakeRejectNote() hands out once. Up
// to kRememberedRejects sources are remembered; the first source past that
// gets one more note saying that further new sources are not described
// (they are still counted).
//   peer_address set, peer_port set: only that address:port is accepted, and
//     Send goes there.
//   peer_address set, peer_port 0: any port on peer_address is accepted, and
//     Send replies to the last accepted source (fails until there is one).
//   peer_address empty: any source is accepted, Send replies to the last
//     source (for echo servers and the relay's listening side only; the HIL
//     server always names its FC).
//
// Receive timestamps (ARCHITECTURE.md, "Time"). With kernel_timestamps the
// socket has SO_TIMESTAMPNS: the kernel stamps each datagram as it is queued by the
// network stack (for loopback: on transmit, inside the sender's sendto; on a
// NIC: in the receive softirq), on CLOCK_REALTIME, the only clock this option
// offers. SO_TIMESTAMPING with SOF_TIMESTAMPING_RX_SOFTWARE was considered:
// it takes the same software stamp at the same place, on the same clock, with
// a larger control message, so it gains nothing without a hardware-stamping
// NIC (which the W5500 rig does not have). The stamp is converted to
// CLOCK_MONOTONIC by subtracting the offset (CLOCK_REALTIME - CLOCK_MONOTONIC)
// sampled right after recvmsg, as the midpoint of a MONOTONIC, REALTIME,
// MONOTONIC read sandwich (the narrowest of up to 4, stopping at one under
// 1 us). Error of the conversion:
//   - The kernel derives CLOCK_REALTIME as CLOCK_MONOTONIC + offs_real, and
//     NTP frequency slewing changes both clocks alike, so as long as
//     offs_real does not change between the stamp and the read, the
//     conversion is exact up to the read sandwich: |error| <= half the gap
//     between the two MONOTONIC reads (two vDSO reads: 20-100 ns, unless the
//     thread is preempted inside the sandwich; on this VM single sandwiches
//     were seen 5-40 us wide a few times per million, which without the
//     retry put a stamp up to 16 us before its datagram's send time).
//   - If CLOCK_REALTIME is stepped (settimeofday, an NTP step, a leap second)
//     between the stamp and the read, the result is off by the step. Such a
//     datagram could in principle land after the read; the result is
//     therefore clamped to the first MONOTONIC read (the datagram certainly
//     arrived before it), never to a future time. A step earlier than the
//     datagram's arrival cannot be detected here; keep the clock disciplined
//     by slewing (chrony's default) on the rig.
// Without a kernel stamp (option off, or the control message missing),
// rx_mono_ns is CLOCK_MONOTONIC read right after recvmsg and
// kernel_timestamp is false; the difference is the time the datagram waited
// in the socket queue plus the wake-up of the receiving thread.
//
// SO_RXQ_OVFL is also enabled: the kernel reports in every datagram how many
// datagrams it has dropped on this socket so far (receive buffer full), so
// those drops are counted (kernel_dropped) rather than hidden. The count is
// the one at the time the reporting datagram was queued: drops after the last
// received datagram show up with the next one.
//
// Real-time safety: Open() allocates and makes set-up system calls. Send,
// SendTo, Receive and WaitReadable never allocate and never block (except
// WaitReadable for at most its timeout): one system call each (Receive one
// per datagram read, rejected ones included). counters() reads atomics;
// last_reject() allocates its result string and is for the reporting side.
//
// Threads: one thread may Receive (and WaitReadable) while another Sends.
// Counters are relaxed atomics, and the reply address learnt by Receive is
// one 64-bit atomic, so that split is race-free. last_reject() must be called
// from the receiving thread (or with it stopped).
#pragma once

#include <netinet/in.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace xvert::link {

struct UdpConfig {
  std::string bind_address = "127.0.0.1";  // dotted quad; "0.0.0.0" binds every interface
  std::uint16_t bind_port = 0;             // 0: the kernel picks one (see local_port())
  std::string peer_address;                // the only accepted source, and where Send goes; see the file comment
  std::uint16_t peer_port = 0;             // 0: any port from peer_address, Send replies to the last valid source
  int dscp = -1;                           // 0..63: IP_TOS = dscp << 2 (ECN bits 0); -1 leaves the default
  int socket_priority = -1;                // 0..6 (up to 7+ with CAP_NET_ADMIN): SO_PRIORITY; -1 leaves it
  int rcvbuf_bytes = 0;                    // > 0: SO_RCVBUF (the kernel doubles it, within rmem_max); 0 leaves it
  int sndbuf_bytes = 0;                    // > 0: SO_SNDBUF (the kernel doubles it, within wmem_max); 0 leaves it
  bool kernel_timestamps = true;           // SO_TIMESTAMPNS, see the file comment
};

class UdpTransport {
 public:
  // How many distinct rejected sources are remembered (each described once).
  static constexpr std::size_t kRememberedRejects = 32;

  // Opens, configures and binds the socket. On failure returns nullptr and,
  // if error is not null, sets it to one line naming the setting and the
  // reason (e.g. "udp: dscp 64 out of range 0..63").
  static std::unique_ptr<UdpTransport> Open(const UdpConfig& config, std::string* error);

  ~UdpTransport();
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  std::uint16_t local_port() const { return local_port_; }
  int fd() const { return fd_; }  // for poll/epoll; owned by this object

  // Sends one datagram to the peer (or the last valid source, see the file
  // comment). Never blocks: returns false, and counts send_failed, on EAGAIN,
  // on any other error, or when there is no one to reply to yet.
  bool Send(const std::uint8_t* data, std::size_t len);
  // Same to an explicit destination (no peer check).
  bool SendTo(const sockaddr_in& to, const std::uint8_t* data, std::size_t len);

  struct Datagram {
    std::size_t len = 0;         // bytes written to buf (<= cap)
    std::size_t wire_len = 0;    // the datagram's size on the wire (> len when truncated)
    std::int64_t rx_mono_ns = 0; // CLOCK_MONOTONIC receive time, see the file comment
    std::int64_t returned_mono_ns = 0;  // CLOCK_MONOTONIC right after recvmsg returned it
    bool kernel_timestamp = false;
    sockaddr_in source{};
    bool truncated = false;      // MSG_TRUNC: larger than cap; the caller counts it as oversized
  };

  // Receives one datagram into buf (capacity cap) without blocking. Returns
  // false when none from the peer is waiting. Datagrams from other sources
  // are consumed, counted and skipped (see the file comment). Truncated
  // datagrams are returned with truncated = true. No allocation: recvmsg
  // with a control buffer on the stack.
  bool Receive(std::uint8_t* buf, std::size_t cap, Datagram* out);

  // Waits until the socket is readable or timeout_ns passes (< 0: forever).
  // Returns true if readable; false on timeout or if a signal interrupted it.
  bool WaitReadable(std::int64_t timeout_ns);

  struct Counters {
    std::uint64_t sent = 0;             // datagrams handed to the kernel
    std::uint64_t send_failed = 0;      // Send/SendTo that returned false
    std::uint64_t received = 0;         // datagrams returned by Receive (truncated ones included)
    std::uint64_t rejected_source = 0;  // datagrams dropped for their source
    std::uint64_t truncated = 0;        // returned with truncated = true
    std::uint64_t kernel_dropped = 0;   // dropped by the kernel, receive buffer full (SO_RXQ_OVFL)
    std::uint64_t receive_errors = 0;   // recvmsg errors other than EAGAIN/EINTR (e.g. ICMP-reported)
  };
  Counters counters() const;

  // One line describing the latest newly seen rejected source ("" if none),
  // e.g. "udp 127.0.0.1:5600: rejected 96-byte datagram from 127.0.0.1:40112
  // (expected 127.0.0.1:5601)". Allocates; see the file comment for threads.
  std::string last_reject() const;

  // The next newly seen rejected source not yet handed out, once each:
  // copies its source ("a.b.c.d:port"), the size of its first datagram and
  // the expected source ("a.b.c.d:port" or "a.b.c.d:any") into *out and
  // returns true; false when there is none. `overflow` is set on the one
  // note that says the table of sources is full (source and size are then
  // those of the first source not remembered). No allocation; receiving
  // thread only.
  struct RejectNote {
    char source[32];
    char expected[32];
    std::size_t wire_len;
    bool overflow;
  };
  bool TakeRejectNote(RejectNote* out);

  // errno of the latest failed send (0 if none), for the one-line error.
  int last_send_errno() const { return last_send_errno_.load(std::memory_order_relaxed); }

 private:
  UdpTransport() = default;

  bool Accepts(const sockaddr_in& source) const;
  void NoteReject(const sockaddr_in& source, std::size_t wire_len);

  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  std::uint32_t local_addr_be_ = 0;
  bool has_peer_address_ = false;
  std::uint32_t peer_addr_be_ = 0;  // network byte order
  std::uint16_t peer_port_be_ = 0;  // network byte order; 0 = any
  bool kernel_timestamps_ = false;

  // Where Send goes when it is not fixed: address (network order) << 16 |
  // port (network order); 0 = nobody yet.
  std::atomic<std::uint64_t> reply_to_{0};

  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::uint64_t> send_failed_{0};
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> rejected_source_{0};
  std::atomic<std::uint64_t> truncated_{0};
  std::atomic<std::uint64_t> kernel_dropped_{0};
  std::atomic<std::uint64_t> receive_errors_{0};
  std::atomic<int> last_send_errno_{0};
  std::uint32_t last_ovfl_ = 0;  // SO_RXQ_OVFL running total last seen (receiving thread only)

  // Receiving thread only.
  std::uint64_t remembered_rejects_[kRememberedRejects] = {};
  std::size_t remembered_count_ = 0;
  char last_reject_[160] = {};
  RejectNote notes_[kRememberedRejects + 1] = {};  // one per remembered source, + the overflow note
  std::size_t notes_count_ = 0;                      // notes written
  std::size_t notes_taken_ = 0;                      // notes handed out by TakeRejectNote
};

// "a.b.c.d:port" (IPv4 dotted quad, port 1..65535; port 0 when allow_zero_port)
// into its parts; false for anything else. Shared by the command lines.
bool ParseEndpoint(const std::string& text, std::string* address, std::uint16_t* port, bool allow_zero_port = false);

}  // namespace xvert::link
