// The two-sided message link (xvert/link/message_link.hpp) over UDP on
// loopback, both ends as the rig opens them: the server's side (peer: the
// FC's port) and the FC's side (bound to its port, accepting the server's
// address). Every downlink arrives whole at the FC with a kernel stamp and
// the server's source, every reply arrives at the server; the FC's Send
// answers the downlink's source; a stranger's datagram is refused with one
// note; an oversized datagram is returned truncated with its true size; the
// counters are exact. The CAN side is tested where vcan exists
// (tests/hil/can_replay_test.cpp, FcLinkCan.*).
#include "xvert/link/message_link.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::link {
namespace {

// Waits up to 2 s for one whole message.
bool ReceiveOne(MessageLink& l, std::uint8_t* buf, std::size_t cap, MessageLink::Message* m) {
  for (int i = 0; i < 200; ++i) {
    if (l.WaitReadable(10'000'000) && l.Receive(buf, cap, m)) return true;
  }
  return false;
}

struct Pair {
  std::unique_ptr<MessageLink> server, fc;
};

// The FC first (the kernel picks its port), then the server aimed at it.
Pair OpenPair(const std::string& fc_accepts = "127.0.0.1") {
  std::string err;
  MessageLinkConfig f;
  f.side = LinkSide::kFc;
  f.udp.bind_address = "127.0.0.1";
  f.udp.peer_address = fc_accepts;
  Pair p;
  p.fc = MessageLink::Open(f, &err);
  EXPECT_TRUE(p.fc) << err;
  if (!p.fc) return p;
  MessageLinkConfig s;
  s.side = LinkSide::kServer;
  s.udp.bind_address = "127.0.0.1";
  s.udp.peer_address = "127.0.0.1";
  s.udp.peer_port = static_cast<std::uint16_t>(p.fc->local_port());
  p.server = MessageLink::Open(s, &err);
  EXPECT_TRUE(p.server) << err;
  return p;
}

TEST(MessageLinkUdp, ExchangesWholeMessagesBothWaysWithStampsAndSources) {
  Pair p = OpenPair();
  ASSERT_TRUE(p.server && p.fc);
  EXPECT_EQ(p.server->Describe(), "UDP 127.0.0.1:" + std::to_string(p.fc->local_port()));
  EXPECT_EQ(p.fc->Describe(), "UDP bound to 127.0.0.1:" + std::to_string(p.fc->local_port()));
  constexpr int kExchanges = 50;
  for (int k = 0; k < kExchanges; ++k) {
    Downlink d{};
    d.run_id = 3;
    d.seq = static_cast<std::uint32_t>(k);
    d.sonar_m = 1.0f;
    d.send_time_ns = static_cast<std::uint64_t>(rt::MonotonicNs());
    std::uint8_t msg[kDownlinkSize];
    ASSERT_EQ(EncodeDownlink(d, msg, sizeof msg), kDownlinkSize);
    ASSERT_TRUE(p.server->Send(msg, sizeof msg, d.seq));

    std::uint8_t down[256];
    MessageLink::Message dm;
    ASSERT_TRUE(ReceiveOne(*p.fc, down, sizeof down, &dm)) << "downlink " << k;
    ASSERT_EQ(dm.len, kDownlinkSize);
    EXPECT_EQ(dm.wire_len, kDownlinkSize);
    EXPECT_FALSE(dm.truncated);
    EXPECT_EQ(std::memcmp(down, msg, sizeof msg), 0);
    EXPECT_TRUE(dm.kernel_timestamp);
    EXPECT_GE(dm.rx_mono_ns, static_cast<std::int64_t>(d.send_time_ns));
    EXPECT_LE(dm.rx_mono_ns, dm.returned_mono_ns);
    EXPECT_EQ(std::string(dm.source).rfind("127.0.0.1:", 0), 0u) << dm.source;

    Uplink u{};
    u.run_id = 3;
    u.echo_seq = d.seq;
    u.echo_send_time_ns = d.send_time_ns;
    u.boot_id = 9;
    std::uint8_t up[kUplinkSize];
    ASSERT_EQ(EncodeUplink(u, up, sizeof up), kUplinkSize);
    ASSERT_TRUE(p.fc->Send(up, sizeof up, d.seq));  // back to the downlink's source

    std::uint8_t rx[256];
    MessageLink::Message um;
    ASSERT_TRUE(ReceiveOne(*p.server, rx, sizeof rx, &um)) << "reply " << k;
    Uplink back{};
    ASSERT_EQ(DecodeUplink(rx, um.len, &back), DecodeError::kOk);
    EXPECT_EQ(back.echo_seq, d.seq);
    EXPECT_EQ(std::string(um.source), "127.0.0.1:" + std::to_string(p.fc->local_port()));
  }
  const MessageLinkCounters s = p.server->counters(), f = p.fc->counters();
  EXPECT_EQ(s.sent, std::uint64_t{kExchanges});
  EXPECT_EQ(s.received, std::uint64_t{kExchanges});
  EXPECT_EQ(f.sent, std::uint64_t{kExchanges});
  EXPECT_EQ(f.received, std::uint64_t{kExchanges});
  EXPECT_EQ(s.rejected() + f.rejected() + s.send_failed + f.send_failed, 0u);
  EXPECT_EQ(f.udp.received, std::uint64_t{kExchanges});  // the socket's own counters come along
  EXPECT_EQ(f.can.frames_received, 0u);
}

TEST(MessageLinkUdp, TheFcSideHasNoOneToAnswerBeforeADownlink) {
  Pair p = OpenPair();
  ASSERT_TRUE(p.fc);
  const std::uint8_t up[kUplinkSize] = {};
  EXPECT_FALSE(p.fc->Send(up, sizeof up, 0));
  EXPECT_EQ(p.fc->counters().send_failed, 1u);
  EXPECT_EQ(p.fc->counters().sent, 0u);
}

TEST(MessageLinkUdp, AStrangerIsRefusedWithOneNoteAndAnOversizedDatagramKeepsItsSize) {
  Pair p = OpenPair("127.0.0.1");
  ASSERT_TRUE(p.server && p.fc);
  // A stranger on another loopback address writes to the FC's port.
  std::string err;
  UdpConfig sc;
  sc.bind_address = "127.0.0.2";
  sc.peer_address = "127.0.0.1";
  sc.peer_port = static_cast<std::uint16_t>(p.fc->local_port());
  auto stranger = UdpTransport::Open(sc, &err);
  ASSERT_TRUE(stranger) << err;
  const std::uint8_t junk[kDownlinkSize] = {1, 2, 3};
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(stranger->Send(junk, sizeof junk));
  // Then the server, with a datagram too long for the caller's buffer.
  std::uint8_t big[3000] = {};
  ASSERT_TRUE(p.server->Send(big, sizeof big, 0));
  std::uint8_t buf[256];
  MessageLink::Message m;
  ASSERT_TRUE(ReceiveOne(*p.fc, buf, sizeof buf, &m));
  EXPECT_TRUE(m.truncated);
  EXPECT_EQ(m.len, sizeof buf);
  EXPECT_EQ(m.wire_len, sizeof big);
  MessageLink::RejectNote note;
  ASSERT_TRUE(p.fc->TakeRejectNote(&note));
  EXPECT_EQ(std::string(note.source).rfind("127.0.0.2:", 0), 0u) << note.source;
  EXPECT_EQ(note.wire_len, sizeof junk);
  EXPECT_FALSE(p.fc->TakeRejectNote(&note));  // once per source
  const MessageLinkCounters f = p.fc->counters();
  EXPECT_EQ(f.rejected_source, 3u);
  EXPECT_EQ(f.received, 1u);
}

TEST(MessageLink, TransportNamesAndABadCanBaseId) {
  LinkTransport t = LinkTransport::kCan;
  EXPECT_TRUE(ParseTransport("udp", &t));
  EXPECT_EQ(t, LinkTransport::kUdp);
  EXPECT_TRUE(ParseTransport("can", &t));
  EXPECT_EQ(t, LinkTransport::kCan);
  EXPECT_FALSE(ParseTransport("tcp", &t));
  EXPECT_STREQ(ToString(LinkTransport::kUdp), "udp");
  EXPECT_STREQ(ToString(LinkTransport::kCan), "can");
  MessageLinkConfig c;
  c.transport = LinkTransport::kCan;
  c.side = LinkSide::kFc;
  c.can.interface = "vcan0";
  c.can.base_id = 0x121;  // odd: the uplink would collide with the next rig's downlink
  std::string err;
  EXPECT_EQ(MessageLink::Open(c, &err), nullptr);
  EXPECT_NE(err.find("base id 0x121 must be even"), std::string::npos) << err;
}

}  // namespace
}  // namespace xvert::link
