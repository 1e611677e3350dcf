#pragma once
// The Foxglove WebSocket protocol (foxglove.websocket.v1) and the page, on one port. On connect a client gets
// serverInfo (with the "time" capability: the sim clock) and the advertisement of every channel; it subscribes
// and unsubscribes by channel, and gets each message as a binary frame (opcode 1: subscription id, timestamp in
// ns, the JSON payload). Plain HTTP GETs on the same port serve the page's files from one folder, and requests
// under /api/ go to ServerOptions::api.
//
// publish() may be called from any thread, and flush() sends what was published; the sockets are written on
// the server's own thread. Each client has
// a bounded queue (client_queue.hpp): what a slow client cannot take is dropped oldest first and counted.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace swarm::view {

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string schema_name;
  std::string schema;  // jsonschema, as text
  bool latched = false;  // its last message goes to every new subscriber at once
};

// A request under /api/ on the page's port, and its answer (the page's timeline of a recording).
struct HttpRequest {
  std::string method, path, query, body;  // query: what follows '?', undecoded
};
struct HttpReply {
  int status = 404;
  std::string content_type = "application/json";
  std::string body;
};

struct ServerOptions {
  std::string bind = "127.0.0.1";
  int port = 8765;            // 0: any free port (port() tells which)
  std::string web_root;       // the page's folder ("" or missing: no page, the protocol only)
  std::size_t queue_frames = 1024;
  std::string name = "swarm-view";
  // Answers the requests under /api/ (GET and POST), on the server's thread; none: 404.
  std::function<HttpReply(const HttpRequest&)> api;
  std::size_t max_body_bytes = std::size_t(2) << 30;  // a POST's body (an uploaded recording)
};

struct ClientStats {
  std::uint64_t dropped = 0, sent = 0;
  std::size_t queued = 0;
};

class FoxgloveServer {
 public:
  // Listens at once; throws std::runtime_error when the address cannot be bound (say which and why).
  FoxgloveServer(ServerOptions options, std::vector<Channel> channels);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  int port() const;
  std::size_t clients() const;
  bool subscribed(std::uint32_t channel) const;
  // A message on `channel` with timestamp `ns` for every client subscribed to it. With `latch`, it is kept
  // (the newest per `key`, e.g. per agent) and sent to every later subscriber of the channel at once.
  void publish(std::uint32_t channel, std::uint64_t ns, const std::string& payload, bool latch = false,
               std::uint32_t key = 0);
  // The same to each subscribed client, with a payload made from that client's own numbers.
  void publishPerClient(std::uint32_t channel, std::uint64_t ns,
                        const std::function<std::string(const ClientStats&)>& payload);
  // The protocol's time message (the sim clock) to every client.
  void broadcastTime(std::uint64_t ns);
  // Hands what was published since the last call to the sockets (on the server's thread). A loop that publishes
  // many messages at once calls it once after them: one wake-up of the server's thread instead of one each.
  void flush();
  // Every client's numbers so far (dropped and sent frames, what waits).
  std::vector<ClientStats> stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarm::view
