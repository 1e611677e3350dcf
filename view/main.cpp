// swarm-view: watch a running swarm live. A read-only DDS participant (like swarm-spy: it never slows the
// swarm, and a lockstep run replays byte for byte with it attached) that serves, on one port, the Foxglove
// WebSocket protocol (Foxglove or Lichtblick draw the swarm in their 3-D panel) and a self-contained page
// (three.js, no CDN) at http://BIND:PORT/. The page can also open a recording (MCAP) and scrub through it
// (view/recording_player.hpp; --recording FILE opens one at start). See view/view_link.hpp and docs/design.md
// ("The live view").
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <unistd.h>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/log/log.hpp"
#include "view/foxglove_server.hpp"
#include "view/recording_player.hpp"
#include "view/view_link.hpp"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-view: watch a running skyswarm live (Foxglove WebSocket protocol and a browser page)");
  swarm::view::ServerOptions server;
  std::string log_level = "info";
  server.web_root = swarm::shareDir() + "/view";
  swarm::dds::DdsFlags dds_flags("localhost-udp");
  app.add_option("--port", server.port, "TCP port of the page and the Foxglove protocol (0: any free one)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--bind", server.bind, "address to listen on (127.0.0.1: this machine only)");
  app.add_option("--web-root", server.web_root, "the page's folder");
  app.add_option("--queue", server.queue_frames, "frames each client may have waiting; older ones are dropped")
      ->check(CLI::Range(16, 1 << 20));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  std::string recording;
  app.add_option("--recording", recording,
                 "show this recording (swarm-launch --record, swarm-spy record) with a timeline instead of the live "
                 "swarm, until the page closes it")
      ->check(CLI::ExistingFile);
  dds_flags.addTo(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    swarm::log::init("swarm-view", log_level);
    const swarm::dds::DdsOptions dds = dds_flags.finish();
    std::error_code ec;
    if (!std::filesystem::exists(server.web_root + "/three/three.module.js", ec)) {
      spdlog::warn(
          "no page: {} lacks three/three.module.js (scripts/install-deps installs three.js, the build "
          "copies it); the Foxglove protocol is served all the same",
          server.web_root);
    }
    // Uploads of earlier swarm-view processes killed before they could remove them.
    if (const int stale = swarm::view::SpoolDir::removeStale("swarm-view"); stale > 0) {
      spdlog::info("removed {} upload folder(s) of swarm-view processes that no longer run", stale);
    }
    // Made before the server and destroyed after it: the server's thread answers /api/ with it until it stops.
    std::unique_ptr<swarm::view::RecordingService> recordings;
    std::atomic<swarm::view::RecordingService*> service{nullptr};  // set once the server is up
    server.api = [&service](const swarm::view::HttpRequest& r) {
      swarm::view::RecordingService* s = service.load();
      return s ? s->handle(r) : swarm::view::HttpReply{503, "application/json", "{}\n"};
    };
    swarm::view::FoxgloveServer ws(server, swarm::view::viewChannels());
    recordings = std::make_unique<swarm::view::RecordingService>(ws);
    if (!recording.empty()) {
      try {
        recordings->open(recording, std::filesystem::path(recording).filename().string());
      } catch (const std::runtime_error& e) {  // not a recording: bad input
        spdlog::error("--recording {}", e.what());
        return 2;
      }
    }
    service = recordings.get();
    swarm::terminateWithLauncher();
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    swarm::view::ViewLink link(dds, ws);
    // The one line a launcher or a test waits for: where to point a browser or Foxglove.
    std::printf("swarm-view: http://%s:%d/ (Foxglove: ws://%s:%d) on DDS domain %d\n", server.bind.c_str(), ws.port(),
                server.bind.c_str(), ws.port(), dds.domain);
    std::fflush(stdout);
    link.run(g_stop, [&recordings] { return recordings->active(); });
    return 0;
  } catch (const std::invalid_argument& e) {  // a bad flag or file
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
