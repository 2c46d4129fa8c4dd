// The Foxglove WebSocket server (hil/foxglove_ws.hpp): the binary frame
// layouts, and a real server on a loopback port driven by a WebSocket
// client written here on a plain socket (handshake, the server's text
// frames, masked client frames), independent of WebSocket++.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "xvert/hil/foxglove_ws.hpp"

namespace {

namespace fg = xvert::hil::foxglove;
using nlohmann::json;

std::uint64_t Le(const std::string& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}

TEST(FoxgloveWs, MessageDataAndTimeFrames) {
  const std::string f = fg::MessageDataFrame(0x01020304u, 0x1122334455667788ull, std::string("\x00\x01\x00\x00xy", 6));
  ASSERT_EQ(f.size(), 1u + 4 + 8 + 6);
  EXPECT_EQ(f[0], '\x01');
  EXPECT_EQ(Le(f, 1, 4), 0x01020304u) << "subscription id, little endian";
  EXPECT_EQ(Le(f, 5, 8), 0x1122334455667788ull) << "timestamp, little endian";
  EXPECT_EQ(f.substr(13), std::string("\x00\x01\x00\x00xy", 6));
  const std::string t = fg::TimeFrame(42);
  ASSERT_EQ(t.size(), 9u);
  EXPECT_EQ(t[0], '\x02');
  EXPECT_EQ(Le(t, 1, 8), 42u);
}

TEST(FoxgloveWs, ServerInfoAndAdvertiseJson) {
  fg::ServerOptions o;
  o.name = "n";
  const json info = json::parse(fg::ServerInfoJson(o, "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "n");
  EXPECT_EQ(info["sessionId"], "s1");
  EXPECT_EQ(info["capabilities"], json::array({"time"}));
  const json adv = json::parse(fg::AdvertiseJson({{3, "t", "cdr", "a::B", "omgidl", "module a { struct B { long x; }; };"}}));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 1u);
  EXPECT_EQ(adv["channels"][0]["id"], 3);
  EXPECT_EQ(adv["channels"][0]["topic"], "t");
  EXPECT_EQ(adv["channels"][0]["encoding"], "cdr");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "a::B");
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "omgidl");
  EXPECT_EQ(adv["channels"][0]["schema"], "module a { struct B { long x; }; };");
}

// A minimal WebSocket client on a blocking socket with timeouts.
class RawClient {
 public:
  explicit RawClient(std::uint16_t port, const char* subprotocol = fg::kSubprotocol) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    const int rcvbuf = 4096;  // a small TCP window: a client that stops reading blocks the server quickly
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    std::string req = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
    if (subprotocol) req += std::string("Sec-WebSocket-Protocol: ") + subprotocol + "\r\n";
    req += "\r\n";
    Send(req);
    while (buf_.find("\r\n\r\n") == std::string::npos && Fill()) {
    }
    const std::size_t end = buf_.find("\r\n\r\n");
    if (end != std::string::npos) {
      response_ = buf_.substr(0, end);
      buf_.erase(0, end + 4);
    }
  }
  ~RawClient() { close(fd_); }
  const std::string& response() const { return response_; }

  // The next server frame: opcode and payload; opcode -1 on timeout or close.
  std::pair<int, std::string> Next() {
    for (;;) {
      if (buf_.size() >= 2) {
        std::uint64_t n = static_cast<unsigned char>(buf_[1]) & 0x7F;
        std::size_t at = 2;
        if (n == 126 && buf_.size() >= 4) {
          n = (std::uint64_t(static_cast<unsigned char>(buf_[2])) << 8) | static_cast<unsigned char>(buf_[3]);
          at = 4;
        } else if (n == 127 && buf_.size() >= 10) {
          n = 0;
          for (int i = 0; i < 8; ++i) n = (n << 8) | static_cast<unsigned char>(buf_[2 + i]);
          at = 10;
        }
        if ((n < 126 || at > 2) && buf_.size() >= at + n) {
          const int op = static_cast<unsigned char>(buf_[0]) & 0x0F;
          std::string payload = buf_.substr(at, n);
          buf_.erase(0, at + n);
          return {op, payload};
        }
      }
      if (!Fill()) return {-1, {}};
    }
  }
  // A masked text frame.
  void SendText(const std::string& s) {
    std::string f(1, '\x81');
    const unsigned char mask[4] = {0x12, 0x34, 0x56, 0x78};
    if (s.size() < 126) {
      f += static_cast<char>(0x80 | s.size());
    } else {
      f += static_cast<char>(0x80 | 126);
      f += static_cast<char>((s.size() >> 8) & 0xFF);
      f += static_cast<char>(s.size() & 0xFF);
    }
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < s.size(); ++i) f += static_cast<char>(s[i] ^ mask[i % 4]);
    Send(f);
  }
  // The next text message whose op is `op` (binary frames in between are skipped).
  json NextJson(const std::string& op) {
    for (;;) {
      auto [code, payload] = Next();
      if (code < 0) return json();
      if (code != 1) continue;
      json j = json::parse(payload, nullptr, false);
      if (j.is_object() && j.value("op", "") == op) return j;
    }
  }
  // The next Message Data frame (binary, opcode byte 0x01).
  std::string NextMessageData() {
    for (;;) {
      auto [code, payload] = Next();
      if (code < 0) return {};
      if (code == 2 && !payload.empty() && payload[0] == '\x01') return payload;
    }
  }
  bool connected() const { return connected_; }

 private:
  void Send(const std::string& s) {
    if (send(fd_, s.data(), s.size(), MSG_NOSIGNAL) < 0) connected_ = false;
  }
  bool Fill() {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 3000) <= 0) return false;
    char b[65536];
    const ssize_t n = recv(fd_, b, sizeof b, 0);
    if (n <= 0) return false;
    buf_.append(b, static_cast<std::size_t>(n));
    return true;
  }
  int fd_ = -1;
  bool connected_ = false;
  std::string buf_, response_;
};

std::vector<fg::Channel> TwoChannels() {
  return {{1, "a", "cdr", "x::A", "omgidl", "module x { struct A { long v; }; };"},
          {2, "b", "json", "B", "jsonschema", "{}"}};
}

TEST(FoxgloveWs, ServesSubscribersOverARealSocket) {
  fg::ServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.time_period_ns = 50'000'000;
  fg::Server server(o);
  std::string err;
  ASSERT_TRUE(server.Start(TwoChannels(), &err)) << err;
  ASSERT_NE(server.port(), 0);

  RawClient c(server.port());
  ASSERT_TRUE(c.connected());
  EXPECT_NE(c.response().find("101"), std::string::npos) << c.response();
  EXPECT_NE(c.response().find("foxglove.websocket.v1"), std::string::npos) << c.response();
  const json info = c.NextJson("serverInfo");
  EXPECT_EQ(info["capabilities"], json::array({"time"}));
  const json adv = c.NextJson("advertise");
  ASSERT_EQ(adv["channels"].size(), 2u);

  c.SendText(R"({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": 2}, {"id": 8, "channelId": 99}]})");
  const json st = c.NextJson("status");
  EXPECT_EQ(st["level"], 2);
  EXPECT_NE(st["message"].get<std::string>().find("99"), std::string::npos) << "unknown channel refused";
  // Published on both channels: only channel 2 comes, under subscription 7.
  for (int i = 0; i < 50 && server.Clients().at(0).subscribes == 0; ++i) usleep(10'000);
  server.Publish(1, 5, "not subscribed");
  server.Publish(2, 123456789, "{\"k\": 1}");
  const std::string m = c.NextMessageData();
  ASSERT_EQ(m.size(), 13u + 8);
  EXPECT_EQ(Le(m, 1, 4), 7u);
  EXPECT_EQ(Le(m, 5, 8), 123456789u);
  EXPECT_EQ(m.substr(13), "{\"k\": 1}");
  // A Time frame comes every 50 ms.
  bool time_seen = false;
  for (int i = 0; i < 50 && !time_seen; ++i) {
    auto [code, payload] = c.Next();
    time_seen = code == 2 && payload.size() == 9 && payload[0] == '\x02';
  }
  EXPECT_TRUE(time_seen);
  // Unsubscribed: nothing more on channel 2.
  c.SendText(R"({"op": "unsubscribe", "subscriptionIds": [7]})");
  for (int i = 0; i < 50 && server.Clients().at(0).unsubscribes == 0; ++i) usleep(10'000);
  server.Publish(2, 1, "after");
  server.Publish(2, 2, "after");
  usleep(100'000);
  const auto clients = server.Clients();
  ASSERT_EQ(clients.size(), 1u);
  EXPECT_EQ(clients[0].messages_sent, 1u);
  EXPECT_EQ(clients[0].messages_dropped, 0u);
  EXPECT_EQ(clients[0].subscribes, 1u);
  EXPECT_EQ(clients[0].unsubscribes, 1u);
  EXPECT_TRUE(clients[0].open);
  server.Stop();
  EXPECT_FALSE(server.Clients().at(0).open);
}

// Channels advertised after Start (a lab's bridge finding a rig): a client
// already connected gets an advertise of the new ones only, and can
// subscribe to them; a later client gets them all on connect; an id in use
// is ignored.
TEST(FoxgloveWs, AdvertisesChannelsAddedWhileRunning) {
  fg::ServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.time_period_ns = 0;
  fg::Server server(o);
  std::string err;
  ASSERT_TRUE(server.Start({}, &err)) << err;
  RawClient early(server.port());
  ASSERT_TRUE(early.connected());
  EXPECT_EQ(early.NextJson("advertise")["channels"].size(), 0u);
  server.Advertise({{9, "/rig_a/a", "cdr", "x::A", "omgidl", "module x { struct A { long v; }; };"},
                    {10, "/rig_a/b", "json", "B", "jsonschema", "{}"}});
  const json more = early.NextJson("advertise");
  ASSERT_EQ(more["channels"].size(), 2u);
  EXPECT_EQ(more["channels"][0]["id"], 9);
  EXPECT_EQ(more["channels"][0]["topic"], "/rig_a/a");
  EXPECT_EQ(more["channels"][1]["topic"], "/rig_a/b");
  server.Advertise({{9, "/rig_z/a", "cdr", "x::A", "omgidl", "-"}, {17, "/rig_b/a", "cdr", "x::A", "omgidl", "-"}});
  const json only_new = early.NextJson("advertise");
  ASSERT_EQ(only_new["channels"].size(), 1u) << "id 9 is in use";
  EXPECT_EQ(only_new["channels"][0]["topic"], "/rig_b/a");
  early.SendText(R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 10}]})");
  for (int i = 0; i < 50 && server.Clients().at(0).subscribes == 0; ++i) usleep(10'000);
  ASSERT_EQ(server.Clients().at(0).subscribes, 1u);
  server.Publish(10, 42, "{}");
  const std::string m = early.NextMessageData();
  ASSERT_EQ(m.size(), 13u + 2);
  EXPECT_EQ(Le(m, 1, 4), 1u);

  RawClient late(server.port());
  ASSERT_TRUE(late.connected());
  const json all = late.NextJson("advertise");
  ASSERT_EQ(all["channels"].size(), 3u);
  EXPECT_EQ(all["channels"][2]["id"], 17);
  server.Stop();
}

TEST(FoxgloveWs, RefusesAClientWithoutTheSubprotocol) {
  fg::ServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  fg::Server server(o);
  std::string err;
  ASSERT_TRUE(server.Start(TwoChannels(), &err)) << err;
  RawClient c(server.port(), nullptr);
  EXPECT_EQ(c.response().find("101"), std::string::npos) << c.response();
  server.Stop();
}

// A client that never reads: its queue fills to the bound, then frames are
// dropped and counted, and Publish never waits.
TEST(FoxgloveWs, ASlowClientLosesFramesNotThePublisher) {
  fg::ServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.client_queue_bytes = 32 * 1024;
  o.socket_send_buffer_bytes = 16 * 1024;
  o.time_period_ns = 0;
  fg::Server server(o);
  std::string err;
  ASSERT_TRUE(server.Start(TwoChannels(), &err)) << err;
  RawClient c(server.port());
  c.NextJson("advertise");
  c.SendText(R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 1}]})");
  for (int i = 0; i < 50 && server.Clients().at(0).subscribes == 0; ++i) usleep(10'000);
  const std::string payload(1000, 'p');
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20000; ++i) server.Publish(1, static_cast<std::uint64_t>(i), payload);  // 20 MB, never read
  const double publish_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  usleep(300'000);
  const fg::ClientStats s = server.Clients().at(0);
  EXPECT_EQ(s.messages_sent + s.messages_dropped, 20000u);
  EXPECT_GT(s.messages_dropped, 15000u);
  EXPECT_LE(s.max_queued_bytes, o.client_queue_bytes);
  EXPECT_LT(publish_s, 2.0) << "Publish does not wait for the client";
  server.Stop();
}

}  // namespace
