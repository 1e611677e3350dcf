#include "view/foxglove_server.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "view/client_queue.hpp"

namespace swarm::view {
namespace {

using nlohmann::json;
using WsServer = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kMessageData = 1;
constexpr std::uint8_t kTime = 2;
// A connection whose socket holds more than this unsent stops taking frames from its queue for now.
constexpr std::size_t kMaxBuffered = 1 << 20;

void putLe(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string contentType(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".json") return "application/json";
  return "application/octet-stream";
}

}  // namespace

struct FoxgloveServer::Impl {
  struct Client {
    explicit Client(std::size_t capacity) : queue(capacity) {}
    ClientQueue queue;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  };

  ServerOptions options;
  std::map<std::uint32_t, Channel> channels;
  std::map<std::string, std::string> files;  // URL path -> file (the page's folder, listed at start)
  WsServer ws;
  std::thread thread;
  int port = 0;
  std::atomic<bool> flush_posted{false};
  std::atomic<bool> queued{false};  // a frame was queued since the last FoxgloveServer::flush()
  mutable std::mutex mutex;  // clients, latched
  std::map<Handle, Client, std::owner_less<Handle>> clients;
  // channel -> key -> (ns, payload)
  std::map<std::uint32_t, std::map<std::uint32_t, std::pair<std::uint64_t, std::string>>> latched;

  static std::string messageFrame(std::uint32_t subscription, std::uint64_t ns, const std::string& payload) {
    std::string f;
    f.reserve(13 + payload.size());
    f.push_back(static_cast<char>(kMessageData));
    putLe(f, subscription, 4);
    putLe(f, ns, 8);
    f += payload;
    return f;
  }

  void listFiles() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (options.web_root.empty() || !fs::is_directory(options.web_root, ec)) return;
    for (auto it = fs::recursive_directory_iterator(options.web_root, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      const std::string rel = fs::relative(it->path(), options.web_root, ec).generic_string();
      files["/" + rel] = it->path().string();
    }
    if (files.count("/index.html") != 0) files["/"] = files["/index.html"];
  }

  void onHttp(Handle h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    const std::string method = con->get_request().get_method();
    std::string path = con->get_resource();
    std::string query;
    if (const auto q = path.find('?'); q != std::string::npos) {
      query = path.substr(q + 1);
      path.resize(q);
    }
    if (path.rfind("/api/", 0) == 0) {
      HttpReply r;
      r.body = "{\"error\": \"no API here\"}\n";
      if (options.api) {
        try {
          r = options.api({method, path, query, con->get_request_body()});
        } catch (const std::exception& e) {
          r = {500, "application/json", json{{"error", e.what()}}.dump() + "\n"};
        }
      }
      con->set_status(static_cast<websocketpp::http::status_code::value>(r.status));
      con->append_header("Content-Type", r.content_type);
      con->append_header("Cache-Control", "no-cache");
      con->set_body(r.body);
      return;
    }
    if (method != "GET" && method != "HEAD") {
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      con->set_body("only GET\n");
      return;
    }
    const auto file = files.find(path);
    if (file == files.end()) {
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain; charset=utf-8");
      con->set_body(files.empty() ? "swarm-view serves no page: its folder (" + options.web_root +
                                        ") is missing; the Foxglove protocol is on this port\n"
                                  : "not found: " + path + "\n");
      return;
    }
    std::ifstream in(file->second, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", contentType(file->second));
    con->append_header("Cache-Control", "no-cache");
    con->set_body(body.str());
  }

  bool onValidate(Handle h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    con->set_status(websocketpp::http::status_code::bad_request);
    con->set_body(std::string("swarm-view speaks the ") + kSubprotocol + " subprotocol only\n");
    return false;
  }

  void sendText(Handle h, const json& j) {
    websocketpp::lib::error_code ec;
    ws.send(h, j.dump(), websocketpp::frame::opcode::text, ec);
  }

  void status(Handle h, int level, const std::string& message) {
    sendText(h, {{"op", "status"}, {"level", level}, {"message", message}});
  }

  void onOpen(Handle h) {
    sendText(h, {{"op", "serverInfo"},
                 {"name", options.name},
                 {"capabilities", json::array({"time"})},
                 {"supportedEncodings", json::array()},
                 {"metadata", json::object()},
                 {"sessionId", std::to_string(std::chrono::steady_clock::now().time_since_epoch().count())}});
    json list = json::array();
    for (const auto& [id, c] : channels) {
      list.push_back({{"id", id},
                      {"topic", c.topic},
                      {"encoding", "json"},
                      {"schemaName", c.schema_name},
                      {"schema", c.schema},
                      {"schemaEncoding", "jsonschema"}});
    }
    sendText(h, {{"op", "advertise"}, {"channels", list}});
    std::lock_guard<std::mutex> lock(mutex);
    clients.emplace(h, Client(options.queue_frames));
  }

  void onClose(Handle h) {
    std::lock_guard<std::mutex> lock(mutex);
    clients.erase(h);
  }

  void onMessage(Handle h, WsServer::message_ptr msg) {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      status(h, 1, "binary client messages are not supported (no clientPublish capability); ignored");
      return;
    }
    json j;
    try {
      j = json::parse(msg->get_payload());
    } catch (const json::exception& e) {
      status(h, 2, std::string("a client message that is not JSON: ") + e.what());
      return;
    }
    const std::string op = j.is_object() && j.contains("op") && j["op"].is_string() ? j["op"].get<std::string>() : "";
    if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
      subscribe(h, j["subscriptions"]);
    } else if (op == "unsubscribe" && j.contains("subscriptionIds") && j["subscriptionIds"].is_array()) {
      std::lock_guard<std::mutex> lock(mutex);
      auto client = clients.find(h);
      if (client == clients.end()) return;
      for (const json& id : j["subscriptionIds"]) {
        if (id.is_number_unsigned()) client->second.subscriptions.erase(id.get<std::uint32_t>());
      }
    } else {
      status(h, 1, "unsupported client message '" + (op.empty() ? msg->get_payload().substr(0, 60) : op) +
                       "' (this server takes subscribe and unsubscribe)");
    }
  }

  void subscribe(Handle h, const json& list) {
    std::vector<std::string> problems;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto client = clients.find(h);
      if (client == clients.end()) return;
      for (const json& s : list) {
        if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
            !s["channelId"].is_number_unsigned()) {
          problems.push_back("a subscription needs unsigned 'id' and 'channelId': " + s.dump());
          continue;
        }
        const auto id = s["id"].get<std::uint32_t>();
        const auto channel = s["channelId"].get<std::uint32_t>();
        if (channels.count(channel) == 0) {
          problems.push_back("no channel " + std::to_string(channel));
          continue;
        }
        if (client->second.subscriptions.count(id) != 0) {
          problems.push_back("subscription id " + std::to_string(id) + " is in use");
          continue;
        }
        client->second.subscriptions[id] = channel;
        if (const auto l = latched.find(channel); l != latched.end()) {
          for (const auto& [key, message] : l->second) {
            client->second.queue.push({messageFrame(id, message.first, message.second), true});
          }
        }
      }
    }
    for (const std::string& p : problems) status(h, 2, p);
    flush();
  }

  // On the server's thread: hands every client's queued frames to its socket while it keeps up.
  void flush() {
    flush_posted = false;
    bool more = false;
    std::lock_guard<std::mutex> lock(mutex);
    for (auto& [h, client] : clients) {
      websocketpp::lib::error_code ec;
      WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
      if (ec || !con) continue;
      while (!client.queue.empty() && con->get_buffered_amount() < kMaxBuffered) {
        Frame f = client.queue.pop();
        con->send(f.bytes, f.binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
      }
      more = more || !client.queue.empty();
    }
    if (more) {  // a socket is behind: try again shortly
      auto timer = std::make_shared<asio::steady_timer>(ws.get_io_service(), std::chrono::milliseconds(5));
      timer->async_wait([this, timer](const asio::error_code&) { postFlush(); });
    }
  }

  void postFlush() {
    if (flush_posted.exchange(true)) return;
    asio::post(ws.get_io_service(), [this] { flush(); });
  }
};

FoxgloveServer::FoxgloveServer(ServerOptions options, std::vector<Channel> channels) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = std::move(options);
  for (Channel& c : channels) s.channels[c.id] = std::move(c);
  s.listFiles();
  s.ws.clear_access_channels(websocketpp::log::alevel::all);
  s.ws.clear_error_channels(websocketpp::log::elevel::all);
  s.ws.set_max_message_size(1 << 20);
  s.ws.set_max_http_body_size(s.options.max_body_bytes);
  // An upload of a recording is one HTTP request, timed from its first byte to its answer, which comes once the
  // file is open (a 70 MB recording takes a few seconds on a loaded host): the default 5 s is too short.
  s.ws.set_open_handshake_timeout(120000);
  s.ws.init_asio();
  s.ws.set_reuse_addr(true);
  s.ws.set_http_handler([&s](Handle h) { s.onHttp(h); });
  s.ws.set_validate_handler([&s](Handle h) { return s.onValidate(h); });
  s.ws.set_open_handler([&s](Handle h) { s.onOpen(h); });
  s.ws.set_close_handler([&s](Handle h) { s.onClose(h); });
  s.ws.set_fail_handler([&s](Handle h) { s.onClose(h); });
  s.ws.set_message_handler([&s](Handle h, WsServer::message_ptr m) { s.onMessage(h, std::move(m)); });
  asio::error_code ec;
  const asio::ip::address address = asio::ip::make_address(s.options.bind, ec);
  if (ec) throw std::runtime_error("--bind " + s.options.bind + ": not an IP address (" + ec.message() + ")");
  if (s.options.port < 0 || s.options.port > 65535) {
    throw std::runtime_error("--port " + std::to_string(s.options.port) + ": not a port (0-65535)");
  }
  s.ws.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(s.options.port)), ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + s.options.bind + ":" + std::to_string(s.options.port) + ": " +
                             ec.message());
  }
  s.port = s.ws.get_local_endpoint(ec).port();
  s.ws.start_accept(ec);
  if (ec) throw std::runtime_error("cannot accept connections: " + ec.message());
  s.thread = std::thread([&s] {
    try {
      s.ws.run();
    } catch (const std::exception& e) {
      spdlog::error("the WebSocket server stopped: {}", e.what());
    }
  });
}

FoxgloveServer::~FoxgloveServer() {
  Impl& s = *impl_;
  asio::post(s.ws.get_io_service(), [&s] {
    websocketpp::lib::error_code ec;
    s.ws.stop_listening(ec);
    std::lock_guard<std::mutex> lock(s.mutex);
    for (auto& [h, client] : s.clients) s.ws.close(h, websocketpp::close::status::going_away, "swarm-view stops", ec);
  });
  // The close handshakes get a moment; then the loop ends whatever is left.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  s.ws.stop();
  if (s.thread.joinable()) s.thread.join();
}

int FoxgloveServer::port() const { return impl_->port; }

std::size_t FoxgloveServer::clients() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->clients.size();
}

bool FoxgloveServer::subscribed(std::uint32_t channel) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (const auto& [h, client] : impl_->clients) {
    for (const auto& [id, c] : client.subscriptions) {
      if (c == channel) return true;
    }
  }
  return false;
}

void FoxgloveServer::publish(std::uint32_t channel, std::uint64_t ns, const std::string& payload, bool latch,
                             std::uint32_t key) {
  publishPerClient(channel, ns, [&payload](const ClientStats&) { return payload; });
  if (latch) {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->latched[channel][key] = {ns, payload};
  }
}

void FoxgloveServer::publishPerClient(std::uint32_t channel, std::uint64_t ns,
                                      const std::function<std::string(const ClientStats&)>& payload) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (auto& [h, client] : impl_->clients) {
    for (const auto& [id, c] : client.subscriptions) {
      if (c != channel) continue;
      const ClientStats st{client.queue.dropped(), client.queue.sent(), client.queue.size()};
      client.queue.push({Impl::messageFrame(id, ns, payload(st)), true});
      impl_->queued = true;
    }
  }
}

// (A post wakes the server's thread: only when there is something to send.)
void FoxgloveServer::flush() {
  if (impl_->queued.exchange(false)) impl_->postFlush();
}

void FoxgloveServer::broadcastTime(std::uint64_t ns) {
  std::string f;
  f.push_back(static_cast<char>(kTime));
  putLe(f, ns, 8);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (auto& [h, client] : impl_->clients) client.queue.push({f, true});
  impl_->queued = true;
}

std::vector<ClientStats> FoxgloveServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<ClientStats> out;
  for (const auto& [h, client] : impl_->clients) {
    out.push_back({client.queue.dropped(), client.queue.sent(), client.queue.size()});
  }
  return out;
}

}  // namespace swarm::view
