// The Foxglove WebSocket server (foxglove_ws.hpp) on WebSocket++ 0.8 over
// standalone Asio, JSON by nlohmann. Compiled as C++17 (see the header).
//
// All WebSocket++ calls happen on the I/O thread: Publish and Stop post
// their work to it. The per-client statistics are also read by other
// threads (Clients), under stats_mu.
#include "xvert/hil/foxglove_ws.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace xvert::hil::foxglove {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using nlohmann::json;

void PutLe(std::string* b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::uint64_t UnixNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

}  // namespace

std::string MessageDataFrame(std::uint32_t subscription_id, std::uint64_t timestamp_ns, std::string_view payload) {
  std::string f;
  f.reserve(13 + payload.size());
  f.push_back(static_cast<char>(0x01));
  PutLe(&f, subscription_id, 4);
  PutLe(&f, timestamp_ns, 8);
  f.append(payload);
  return f;
}

std::string TimeFrame(std::uint64_t timestamp_ns) {
  std::string f(1, static_cast<char>(0x02));
  PutLe(&f, timestamp_ns, 8);
  return f;
}

std::string ServerInfoJson(const ServerOptions& o, const std::string& session_id) {
  json j = {{"op", "serverInfo"},
            {"name", o.name},
            {"capabilities", o.time_period_ns > 0 ? json::array({"time"}) : json::array()},
            {"supportedEncodings", json::array()},
            {"metadata", json::object()},
            {"sessionId", session_id}};
  return j.dump();
}

std::string AdvertiseJson(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

struct Server::Impl {
  struct Client {
    std::size_t stats_index = 0;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  };

  ServerOptions o;
  WsServer ws;
  std::vector<Channel> channels;
  std::set<std::uint32_t> ids;  // of `channels`
  std::thread thread;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;  // I/O thread only
  std::unique_ptr<asio::steady_timer> time_timer, stop_timer;
  mutable std::mutex stats_mu;
  std::vector<ClientStats> stats;
  std::atomic<std::uint64_t> published{0};
  std::atomic<bool> running{false};
  std::uint16_t bound_port = 0;
  std::string session_id;

  void Status(Hdl h, int level, const std::string& message) {
    websocketpp::lib::error_code ec;
    ws.send(h, json{{"op", "status"}, {"level", level}, {"message", message}}.dump(),
            websocketpp::frame::opcode::text, ec);
  }

  // One binary frame to one client, unless its queue is over the bound.
  // Returns false when dropped.
  bool SendBinary(Hdl h, Client& c, const std::string& frame, bool count) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
    if (ec || !con) return false;
    const std::uint64_t queued = con->get_buffered_amount();
    const bool over = queued + frame.size() > o.client_queue_bytes;
    if (!over) ws.send(h, frame.data(), frame.size(), websocketpp::frame::opcode::binary, ec);
    if (!count) return !over && !ec;
    std::lock_guard<std::mutex> lock(stats_mu);
    ClientStats& s = stats[c.stats_index];
    s.max_queued_bytes = std::max<std::uint64_t>(s.max_queued_bytes, queued);
    if (over || ec) {
      ++s.messages_dropped;
      return false;
    }
    ++s.messages_sent;
    s.bytes_sent += frame.size();
    return true;
  }

  void OnOpen(Hdl h) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
    if (ec) return;
    Client c;
    {
      std::lock_guard<std::mutex> lock(stats_mu);
      ClientStats s;
      s.id = static_cast<std::uint32_t>(stats.size() + 1);
      s.remote = con->get_remote_endpoint();
      s.open = true;
      c.stats_index = stats.size();
      stats.push_back(s);
    }
    clients[h] = c;
    // Socket options once the socket is connected (WebSocket++'s socket
    // init handler runs before the accept, on a socket not yet open).
    std::error_code se;
    con->get_raw_socket().set_option(asio::ip::tcp::no_delay(true), se);
    if (o.socket_send_buffer_bytes > 0)
      con->get_raw_socket().set_option(asio::socket_base::send_buffer_size(o.socket_send_buffer_bytes), se);
    ws.send(h, ServerInfoJson(o, session_id), websocketpp::frame::opcode::text, ec);
    if (!ec) ws.send(h, AdvertiseJson(channels), websocketpp::frame::opcode::text, ec);
  }

  void OnClose(Hdl h) {
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    {
      std::lock_guard<std::mutex> lock(stats_mu);
      stats[it->second.stats_index].open = false;
    }
    clients.erase(it);
  }

  void OnMessage(Hdl h, WsServer::message_ptr msg) {
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    Client& c = it->second;
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      Status(h, 1, "binary client messages are not supported by this server");
      return;
    }
    json j = json::parse(msg->get_payload(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      Status(h, 2, "not a JSON object with an \"op\"");
      return;
    }
    const std::string op = j["op"];
    if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
      for (const json& s : j["subscriptions"]) {
        if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
            !s["channelId"].is_number_unsigned()) {
          Status(h, 2, "subscribe: each subscription needs an unsigned id and channelId");
          continue;
        }
        const auto sub = s["id"].get<std::uint32_t>();
        const auto ch = s["channelId"].get<std::uint32_t>();
        if (!ids.count(ch)) {
          Status(h, 2, "subscribe: no channel " + std::to_string(ch));
        } else if (c.subscriptions.count(sub)) {
          Status(h, 2, "subscribe: subscription id " + std::to_string(sub) + " is in use");
        } else {
          c.subscriptions[sub] = ch;
          std::lock_guard<std::mutex> lock(stats_mu);
          ++stats[c.stats_index].subscribes;
        }
      }
    } else if (op == "unsubscribe" && j.contains("subscriptionIds") && j["subscriptionIds"].is_array()) {
      for (const json& s : j["subscriptionIds"]) {
        if (!s.is_number_unsigned() || c.subscriptions.erase(s.get<std::uint32_t>()) == 0) {
          Status(h, 1, "unsubscribe: no such subscription " + s.dump());
          continue;
        }
        std::lock_guard<std::mutex> lock(stats_mu);
        ++stats[c.stats_index].unsubscribes;
      }
    } else {
      Status(h, 1, "unsupported operation \"" + op + "\"");
    }
  }

  void ArmTimeTimer() {
    if (o.time_period_ns <= 0) return;
    time_timer->expires_after(std::chrono::nanoseconds(o.time_period_ns));
    time_timer->async_wait([this](const std::error_code& ec) {
      if (ec || !running.load()) return;
      const std::string f = TimeFrame(UnixNs());
      for (auto& [h, c] : clients) SendBinary(h, c, f, false);
      ArmTimeTimer();
    });
  }
};

Server::Server(ServerOptions o) : impl_(std::make_unique<Impl>()) { impl_->o = std::move(o); }

Server::~Server() { Stop(); }

bool Server::Start(std::vector<Channel> channels, std::string* error) {
  Impl& m = *impl_;
  m.channels = std::move(channels);
  for (const Channel& c : m.channels) m.ids.insert(c.id);
  std::random_device rd;
  char sid[32];
  std::snprintf(sid, sizeof sid, "%08x%08x", rd(), rd());
  m.session_id = sid;

  // No WebSocket++ logging: a client's socket errors end its connection
  // (the close or fail handler), which is all this server needs to know.
  m.ws.clear_access_channels(websocketpp::log::alevel::all);
  m.ws.clear_error_channels(websocketpp::log::elevel::all);
  websocketpp::lib::error_code ec;
  m.ws.init_asio(ec);
  if (ec) {
    *error = "asio: " + ec.message();
    return false;
  }
  m.ws.set_reuse_addr(true);
  m.ws.set_validate_handler([this](Hdl h) {
    websocketpp::lib::error_code e;
    WsServer::connection_ptr con = impl_->ws.get_con_from_hdl(h, e);
    if (e) return false;
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(p, e);
        return !e;
      }
    }
    return false;  // the protocol requires the subprotocol
  });
  m.ws.set_open_handler([this](Hdl h) { impl_->OnOpen(h); });
  m.ws.set_close_handler([this](Hdl h) { impl_->OnClose(h); });
  m.ws.set_fail_handler([this](Hdl h) { impl_->OnClose(h); });
  m.ws.set_message_handler([this](Hdl h, WsServer::message_ptr msg) { impl_->OnMessage(h, msg); });

  std::error_code aec;
  const asio::ip::address addr = asio::ip::make_address(m.o.address, aec);
  if (aec) {
    *error = "address " + m.o.address + ": " + aec.message();
    return false;
  }
  m.ws.listen(asio::ip::tcp::endpoint(addr, m.o.port), ec);
  if (ec) {
    *error = "listen on " + m.o.address + ":" + std::to_string(m.o.port) + ": " + ec.message();
    return false;
  }
  m.ws.start_accept(ec);
  if (ec) {
    *error = "accept: " + ec.message();
    return false;
  }
  m.bound_port = m.ws.get_local_endpoint(ec).port();
  m.time_timer = std::make_unique<asio::steady_timer>(m.ws.get_io_service());
  m.stop_timer = std::make_unique<asio::steady_timer>(m.ws.get_io_service());
  m.running.store(true);
  m.ArmTimeTimer();
  m.thread = std::thread([this] { impl_->ws.run(); });
  return true;
}

std::uint16_t Server::port() const { return impl_->bound_port; }

void Server::Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload) {
  Impl& m = *impl_;
  if (!m.running.load()) return;
  m.published.fetch_add(1);
  auto p = std::make_shared<const std::string>(std::move(payload));
  asio::post(m.ws.get_io_service(), [this, channel_id, timestamp_ns, p] {
    for (auto& [h, c] : impl_->clients)
      for (const auto& [sub, ch] : c.subscriptions)
        if (ch == channel_id) impl_->SendBinary(h, c, MessageDataFrame(sub, timestamp_ns, *p), true);
  });
}

void Server::Stop() {
  Impl& m = *impl_;
  if (!m.running.exchange(false)) return;
  asio::post(m.ws.get_io_service(), [this] {
    Impl& i = *impl_;
    websocketpp::lib::error_code ec;
    i.ws.stop_listening(ec);
    i.time_timer->cancel();
    for (auto& [h, c] : i.clients) i.ws.close(h, websocketpp::close::status::going_away, "server stopping", ec);
    // A client that does not read never completes its close handshake.
    i.stop_timer->expires_after(std::chrono::seconds(1));
    i.stop_timer->async_wait([this](const std::error_code&) { impl_->ws.stop(); });
  });
  if (m.thread.joinable()) m.thread.join();
  // Connections whose close handshake did not complete are gone with the I/O thread.
  std::lock_guard<std::mutex> lock(m.stats_mu);
  for (ClientStats& s : m.stats) s.open = false;
}

void Server::Advertise(std::vector<Channel> more) {
  Impl& m = *impl_;
  if (!m.running.load()) return;
  auto add = std::make_shared<std::vector<Channel>>(std::move(more));
  asio::post(m.ws.get_io_service(), [this, add] {
    Impl& i = *impl_;
    std::vector<Channel> fresh;
    for (Channel& c : *add)
      if (i.ids.insert(c.id).second) fresh.push_back(c);
    if (fresh.empty()) return;
    i.channels.insert(i.channels.end(), fresh.begin(), fresh.end());
    const std::string a = AdvertiseJson(fresh);
    websocketpp::lib::error_code ec;
    for (auto& [h, c] : i.clients) i.ws.send(h, a, websocketpp::frame::opcode::text, ec);
  });
}

std::vector<ClientStats> Server::Clients() const {
  std::lock_guard<std::mutex> lock(impl_->stats_mu);
  return impl_->stats;
}

std::uint64_t Server::published() const { return impl_->published.load(); }

}  // namespace xvert::hil::foxglove
