// A server of the Foxglove WebSocket protocol (subprotocol
// "foxglove.websocket.v1"), for xvert_foxglove_bridge: serverInfo and
// advertise on connect, the client's subscribe / unsubscribe, binary
// Message Data (opcode 0x01: uint32 subscription id, uint64 timestamp,
// payload) and Time (opcode 0x02) frames, status messages for what it
// refuses.
//
// Bounded per client: before each frame to a client, the bytes WebSocket++
// still holds for that client (queued, not yet taken by its socket) are
// compared with Options::client_queue_bytes; over it, the frame is dropped
// and counted for that client. A client that stops reading loses frames;
// the publisher and the other clients never wait for it.
//
// Threads: one I/O thread of its own (Asio); Publish from any thread (it
// hands the payload over to the I/O thread and returns).
//
// This header has no WebSocket++ type in it: WebSocket++ 0.8.2 (Debian
// bookworm) does not compile as C++20, so foxglove_ws.cpp is compiled as
// C++17 on its own and the rest of the project sees only this interface.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace xvert::hil::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         // "cdr", "json"
  std::string schema_name;      // "xvert::msg::SensorFrame"
  std::string schema_encoding;  // "omgidl", "jsonschema"
  std::string schema;           // the schema text
};

struct ClientStats {
  std::uint32_t id = 0;           // 1, 2, ... in order of connection
  std::string remote;             // "127.0.0.1:53420"
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_dropped = 0;  // over client_queue_bytes
  std::uint64_t bytes_sent = 0;
  std::uint64_t max_queued_bytes = 0;
  std::uint64_t subscribes = 0, unsubscribes = 0;
  bool open = false;
};

struct ServerOptions {
  std::string address = "0.0.0.0";
  std::uint16_t port = 8765;  // 0: any free port (port() tells which)
  std::string name = "xvert_foxglove_bridge";
  std::uint64_t client_queue_bytes = 1u << 20;
  int socket_send_buffer_bytes = 0;       // SO_SNDBUF per client (0: the system's)
  std::int64_t time_period_ns = 100'000'000;  // a Time frame this often (0: never)
};

// Pure protocol pieces (tested on their own).
std::string MessageDataFrame(std::uint32_t subscription_id, std::uint64_t timestamp_ns, std::string_view payload);
std::string TimeFrame(std::uint64_t timestamp_ns);
std::string ServerInfoJson(const ServerOptions& o, const std::string& session_id);
std::string AdvertiseJson(const std::vector<Channel>& channels);

class Server {
 public:
  explicit Server(ServerOptions o);
  ~Server();  // Stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Listens, and starts the I/O thread. False and *error if it cannot.
  bool Start(std::vector<Channel> channels, std::string* error);
  std::uint16_t port() const;

  // More channels (ids not yet in use; others are ignored), advertised at
  // once to every connected client and on connect to later ones: the
  // protocol lets a server advertise channels at any time (a lab's bridge
  // does when it finds a new rig). From any thread.
  void Advertise(std::vector<Channel> more);

  // Sends payload on channel_id to every client subscribed to it.
  void Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload);

  // Closes every connection (going away), waits up to a second for the
  // close handshakes, stops the I/O thread.
  void Stop();

  // Every client connected since Start, closed ones included.
  std::vector<ClientStats> Clients() const;
  std::uint64_t published() const;  // Publish calls

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace xvert::hil::foxglove
