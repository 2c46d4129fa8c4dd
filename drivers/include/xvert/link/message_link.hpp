// The link between the HIL server and the flight controller, seen from
// either end, whatever carries it: UDP datagrams (udp_transport.hpp) or CAN /
// CAN FD frames on SocketCAN (can_transport.hpp, fragmented and reassembled
// as PROTOCOL.md, "CAN mapping", prescribes). Both ends see only whole
// messages:
//
//   side      sends      receives   used by
//   kServer   downlinks  uplinks    xvert_hil_server (hil_server/fc_link.hpp)
//   kFc       uplinks    downlinks  xvert_fc_emulator
//
//   Send(message, seq)          one encoded message; seq goes into the CAN
//                               fragment headers (mod 8)
//   WaitReadable, Receive       one whole message's bytes with its receive
//                               time and its source, or nothing
//
// so that each end's decoding, counting and timing is one code path for
// both transports.
//
// Peers. UDP, server side: the FC's address (UdpConfig::peer_*); datagrams
// from any other source are dropped and counted (rejected_source). UDP, FC
// side: bound to its port, it takes datagrams from the server's address
// (peer_address; empty: any source) and Send answers the source of the last
// message it received (the reply goes back where the downlink came from).
// CAN has no source address: the kernel filter admits only the rig's two
// identifiers, and a frame with the identifier this side itself sends,
// arriving here, was sent by someone else (a second server or FC on the bus,
// or a rig with the same base id): it is dropped and counted as
// rejected_source too. Fragments the reassembly rejects (lost, duplicated,
// reordered, corrupted) are counted by cause (can.reassembly) and never reach
// the decoder as a message.
//
// Receive time of a CAN message: the kernel's receive stamp of its last
// fragment (the message exists from then on), as the UDP datagram's own
// stamp; kernel_timestamp says whether the kernel stamped it.
//
// candump log (CAN only, candump_log_path): every frame sent and received, in
// `candump -l` format, for can-utils (log2asc, canplayer) and for
// xvert_can_replay, written off the real-time path by a CandumpRecorder
// (candump_recorder.hpp): a full queue drops the frame from the log
// (counted), never blocks a real-time thread.
//
// Real-time safety: Open (and the destructor) allocate and make set-up
// calls; Send, WaitReadable and Receive never allocate and never block
// (WaitReadable for at most its timeout). Threads: one thread Sends while
// another Receives (the FC side over UDP: one thread does both, Send after
// the Receive it answers). counters() may be called from the receiving
// thread (or after both stopped): the reassembly counters belong to it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "xvert/link/can_mapping.hpp"
#include "xvert/link/can_transport.hpp"
#include "xvert/link/udp_transport.hpp"

namespace xvert::link {

enum class LinkTransport : std::uint8_t { kUdp, kCan };
const char* ToString(LinkTransport t);
bool ParseTransport(const std::string& s, LinkTransport* t);

enum class LinkSide : std::uint8_t { kServer, kFc };

struct MessageLinkConfig {
  LinkTransport transport = LinkTransport::kUdp;
  LinkSide side = LinkSide::kServer;
  UdpConfig udp;                  // transport udp
  CanConfig can;                  // transport can
  std::string candump_log_path;   // transport can: every frame in candump -l format; empty: none
  std::string candump_iface;      // the interface name written in that log; empty: can.interface
};

// The CAN side's own counters (all zero over UDP).
struct CanLinkStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_send_failed = 0;   // frames the socket refused (ENOBUFS: txqueuelen too short)
  std::uint64_t frames_received = 0;
  std::uint64_t receive_errors = 0;
  std::uint64_t foreign_id = 0;           // frames of this side's own sending id from another sender
  Reassembler::Counters reassembly{};     // of the messages this side receives, by cause
  int last_send_errno = 0;
  std::uint64_t log_lines = 0;            // candump log lines written
  std::uint64_t log_dropped = 0;          // frames not logged: a log queue was full (a stalled disk)
  std::uint64_t log_failed = 0;           // lines the writer could not write
};

struct MessageLinkCounters {
  std::uint64_t sent = 0;             // messages wholly handed to the transport
  std::uint64_t send_failed = 0;      // messages not (wholly) sent
  std::uint64_t received = 0;         // whole messages returned by Receive (truncated ones included)
  std::uint64_t rejected_source = 0;  // see the file comment
  std::uint64_t rejected_fragments = 0;  // CAN: frames the reassembly rejected or ignored
  UdpTransport::Counters udp{};       // UDP only: the socket's own counters
  CanLinkStats can;                   // CAN only
  // Everything dropped at the link layer, before decoding.
  std::uint64_t rejected() const { return rejected_source + rejected_fragments; }
};

class MessageLink {
 public:
  // One received message. The field names are those of
  // UdpTransport::Datagram, so that a receive path reads the same for both
  // transports.
  struct Message {
    std::size_t len = 0;           // bytes written to the buffer
    std::size_t wire_len = 0;      // the message's real size (UDP: recvmsg with MSG_TRUNC), >= len
    std::int64_t rx_mono_ns = 0;   // CLOCK_MONOTONIC receive time (see the file comment)
    std::int64_t returned_mono_ns = 0;  // CLOCK_MONOTONIC when the kernel handed it over (recvmsg returned)
    bool kernel_timestamp = false;
    bool truncated = false;        // larger than the buffer: the caller counts it as too long
    char source[40] = {};          // "a.b.c.d:port" (UDP) or "CAN can0 id 0x121", for log lines
  };

  // A newly seen rejected source, once per source (UDP: from the transport's
  // table, see udp_transport.hpp; CAN: the first frame of this side's own
  // sending id from another sender). Written into a caller's buffer: no
  // allocation.
  struct RejectNote {
    char source[40] = {};
    char expected[40] = {};
    std::size_t wire_len = 0;
    bool overflow = false;         // the table of sources is full: later new sources are not described
  };

  // On failure returns nullptr and sets *error to one line naming the
  // transport, the setting and the reason.
  static std::unique_ptr<MessageLink> Open(const MessageLinkConfig& c, std::string* error);

  virtual ~MessageLink() = default;
  MessageLink(const MessageLink&) = delete;
  MessageLink& operator=(const MessageLink&) = delete;

  // Sends one encoded message (server: a downlink; FC: an uplink, seq the
  // echoed frame seq). Real-time safe. False (counted) if it could not go
  // out whole, or (FC side over UDP) if nothing was received to answer yet.
  virtual bool Send(const std::uint8_t* msg, std::size_t len, std::uint32_t seq) = 0;
  virtual bool WaitReadable(std::int64_t timeout_ns) = 0;
  // One whole message of the other side into buf (capacity cap), if one is
  // complete.
  virtual bool Receive(std::uint8_t* buf, std::size_t cap, Message* out) = 0;
  // The next newly seen rejected source not yet handed out (receiving thread).
  virtual bool TakeRejectNote(RejectNote* out) = 0;
  virtual MessageLinkCounters counters() const = 0;
  // Stops and joins the link's own threads (the candump log's), writing
  // what they hold. Call after the sending and receiving threads stopped,
  // before the final counters(). Idempotent.
  virtual void Finish() {}
  // "UDP 127.0.0.1:47801" (the peer; FC side: "UDP bound to 0.0.0.0:47801")
  // or "CAN vcan0 classic, ids 0x120/0x121".
  virtual std::string Describe() const = 0;
  // UDP: the local port (after binding port 0, the one the kernel chose); CAN: 0.
  virtual int local_port() const { return 0; }

 protected:
  MessageLink() = default;
};

}  // namespace xvert::link
