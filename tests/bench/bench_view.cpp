// What watching costs: swarm-view's CPU, and the latency from a ground-truth sample to its WebSocket frame, at
// 16 vehicles (run by `scripts/swarm bench`, printed, never asserted). Targets (issue [14]): at most 5 % of a
// core, and at most 20 ms median latency.
//
// The load is the world's traffic at 16 vehicles, written by this benchmark on a domain of its own (the forest
// of forest-3 widened to 16 vehicles): swarm/world once; swarm/clock and swarm/ground_truth at 100 Hz;
// swarm/fleet (every vehicle's ground truth in one sample) at 20 Hz; a scan of 3000 returns per vehicle at 10 Hz;
// each vehicle's path, trajectory and status at 2 Hz. Every ground truth carries its write time (steady clock)
// as its stamp, so a client knows each frame's latency. The clients are
// in this process too (websocketpp): each subscribes to what the page shows (/world, /vehicles, /plans, /tf,
// /scans, /events, /summary, /view/client). swarm-view runs as its own process; its CPU is read from /proc.
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/dds/options.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/writer.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/node/world_description.hpp"

namespace {

using Steady = std::chrono::steady_clock;
using WsClient = websocketpp::client<websocketpp::config::asio_client>;
using nlohmann::json;

constexpr int kVehicles = 16;
constexpr double kSeconds = 20.0;  // measured, after a warm-up
constexpr double kWarmUp = 3.0;

double steadyNow() { return std::chrono::duration<double>(Steady::now().time_since_epoch()).count(); }

// utime + stime of a process [s].
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(field);
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

swarm::Scenario sixteen() {
  swarm::Scenario sc = swarm::loadScenarioFile(swarm::shareDir() + "/scenarios/forest-3.yaml");
  sc.agents.resize(kVehicles);
  for (int i = 0; i < kVehicles; ++i) {
    swarm::AgentSpec& a = sc.agents[static_cast<std::size_t>(i)];
    a.id = static_cast<std::uint32_t>(i + 1);
    a.start = Eigen::Vector3d(-1.5, -11 + 1.4 * i, 1.0);
    a.goal = a.start + Eigen::Vector3d(40, 0, 0);
  }
  return sc;
}

swarm::Vec3 v3(double x, double y, double z) {
  swarm::Vec3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

// The world's traffic at 16 vehicles, until stopped.
void publish(int domain, const swarm::Scenario& sc, const std::atomic<bool>& stop) {
  swarm::dds::DdsOptions o;
  o.resolve(domain, "localhost", "");
  o = o.forAgents(sc.agentIds());
  swarm::dds::Participant p(o, "swarm-world");
  swarm::dds::Writer<swarm::WorldDescription> world(p);
  swarm::dds::Writer<swarm::Clock> clock(p);
  swarm::dds::Writer<swarm::FleetTruth> fleet(p);
  std::vector<std::unique_ptr<swarm::dds::Writer<swarm::GroundTruth>>> truth;
  std::vector<std::unique_ptr<swarm::dds::Writer<swarm::LidarScan>>> lidar;
  std::vector<std::unique_ptr<swarm::dds::Writer<swarm::Path>>> path;
  std::vector<std::unique_ptr<swarm::dds::Writer<swarm::Trajectory>>> trajectory;
  std::vector<std::unique_ptr<swarm::dds::Writer<swarm::Status>>> status;
  for (const swarm::AgentSpec& a : sc.agents) {
    truth.push_back(std::make_unique<swarm::dds::Writer<swarm::GroundTruth>>(p, a.id));
    lidar.push_back(std::make_unique<swarm::dds::Writer<swarm::LidarScan>>(p, a.id));
    path.push_back(std::make_unique<swarm::dds::Writer<swarm::Path>>(p, a.id));
    trajectory.push_back(std::make_unique<swarm::dds::Writer<swarm::Trajectory>>(p, a.id));
    status.push_back(std::make_unique<swarm::dds::Writer<swarm::Status>>(p, a.id));
  }
  world.write(swarm::sim::describeWorld(sc));
  std::uint64_t tick = 0;
  auto next = Steady::now();
  while (!stop) {
    ++tick;
    const double t = 0.01 * static_cast<double>(tick);
    swarm::Clock c;
    c.header().stamp(steadyNow());
    c.header().seq(tick);
    c.tick(tick);
    c.phase(swarm::PHASE_RUNNING);
    clock.write(c);
    swarm::FleetTruth f;
    for (std::size_t i = 0; i < sc.agents.size(); ++i) {
      const swarm::AgentSpec& a = sc.agents[i];
      const double x = a.start.x() + std::fmod(0.8 * t, 40.0);
      swarm::GroundTruth g;
      g.agent_id(a.id);
      g.header().seq(tick);
      g.header().stamp(steadyNow());  // the write time: each frame's latency is known to the clients
      g.position(v3(x, a.start.y() + 0.3 * std::sin(t + static_cast<double>(i)), 1.0));
      g.orientation().w(1.0);
      g.state(swarm::VEHICLE_FLYING);
      truth[i]->write(g);
      f.vehicles().push_back(g);
      if (tick % 10 == i % 10) {
        swarm::LidarScan s;
        s.agent_id(a.id);
        s.header().seq(tick);
        s.header().stamp(steadyNow());
        std::vector<swarm::Point3f> points(3000);
        for (std::size_t k = 0; k < points.size(); ++k) {
          const double phi = 0.002 * static_cast<double>(k);
          points[k].x(static_cast<float>(x + 5 * std::cos(phi)));
          points[k].y(static_cast<float>(a.start.y() + 5 * std::sin(phi)));
          points[k].z(static_cast<float>(0.5 + 0.001 * static_cast<double>(k % 500)));
        }
        s.points(points);
        lidar[i]->write(s);
      }
      if (tick % 50 == i % 50) {
        swarm::Path pa;
        pa.agent_id(a.id);
        pa.header().seq(tick);
        pa.version(static_cast<std::uint32_t>(tick));
        pa.waypoints({v3(x, a.start.y(), 1), v3(x + 10, a.start.y() + 1, 1), v3(a.goal.x(), a.goal.y(), 1)});
        path[i]->write(pa);
        swarm::Trajectory tr;
        tr.agent_id(a.id);
        tr.header().seq(tick);
        tr.version(static_cast<std::uint32_t>(tick));
        tr.order(6);
        tr.start_time(t);
        tr.knot_interval(0.5);
        std::vector<swarm::Vec3> cps;
        for (int k = 0; k < 20; ++k) cps.push_back(v3(x + 0.4 * k, a.start.y(), 1));
        tr.control_points(cps);
        trajectory[i]->write(tr);
        swarm::Status st;
        st.agent_id(a.id);
        st.header().seq(tick);
        st.version(static_cast<std::uint32_t>(tick));
        st.state(swarm::AGENT_FLYING);
        st.detail("following the trajectory");
        status[i]->write(st);
      }
    }
    if (tick % 5 == 0) {
      f.header().stamp(steadyNow());
      f.header().seq(tick / 5);
      f.tick(tick);
      fleet.write(f);
    }
    next += std::chrono::milliseconds(10);
    std::this_thread::sleep_until(next);
  }
}

// One viewer: subscribes to the page's channels and keeps the latency of every /tf frame.
struct Viewer {
  WsClient ws;
  std::thread thread;
  std::mutex mutex;
  std::vector<double> latencies_ms;
  std::uint64_t frames = 0;
  bool measuring = false;
  std::map<std::uint32_t, std::string> subscription_topic;
  websocketpp::connection_hdl hdl;

  bool scans = false;
  Viewer(int port, bool with_scans) : scans(with_scans) {
    ws.clear_access_channels(websocketpp::log::alevel::all);
    ws.clear_error_channels(websocketpp::log::elevel::all);
    ws.init_asio();
    ws.set_message_handler([this](websocketpp::connection_hdl h, WsClient::message_ptr m) { onMessage(h, m); });
    websocketpp::lib::error_code ec;
    auto con = ws.get_connection("ws://127.0.0.1:" + std::to_string(port), ec);
    if (ec) throw std::runtime_error("cannot connect: " + ec.message());
    con->add_subprotocol("foxglove.websocket.v1");
    hdl = con->get_handle();
    ws.connect(con);
    thread = std::thread([this] { ws.run(); });
  }
  ~Viewer() {
    ws.stop();
    if (thread.joinable()) thread.join();
  }

  void onMessage(websocketpp::connection_hdl h, WsClient::message_ptr m) {
    const std::string& payload = m->get_payload();
    if (m->get_opcode() == websocketpp::frame::opcode::text) {
      const json j = json::parse(payload, nullptr, false);
      if (j.value("op", "") != "advertise") return;
      static const std::vector<std::string> page = {"/world", "/vehicles", "/plans", "/tf",
                                                    "/scans", "/events",   "/summary", "/view/client"};
      json subs = json::array();
      for (const json& c : j["channels"]) {
        const std::string topic = c["topic"];
        if (std::find(page.begin(), page.end(), topic) == page.end()) continue;
        if (topic == "/scans" && !scans) continue;
        const auto id = static_cast<std::uint32_t>(subscription_topic.size() + 1);
        subscription_topic[id] = topic;
        subs.push_back({{"id", id}, {"channelId", c["id"]}});
      }
      websocketpp::lib::error_code ec;
      ws.send(h, json{{"op", "subscribe"}, {"subscriptions", subs}}.dump(), websocketpp::frame::opcode::text, ec);
      return;
    }
    if (payload.size() < 13 || payload[0] != 1) return;
    const double now = steadyNow();
    std::uint32_t sub = 0;
    for (int i = 0; i < 4; ++i) sub |= std::uint32_t{static_cast<unsigned char>(payload[1 + i])} << (8 * i);
    std::uint64_t ns = 0;
    for (int i = 0; i < 8; ++i) ns |= std::uint64_t{static_cast<unsigned char>(payload[5 + i])} << (8 * i);
    std::lock_guard<std::mutex> lock(mutex);
    if (!measuring) return;
    ++frames;
    if (subscription_topic[sub] == "/tf") latencies_ms.push_back(1e3 * (now - static_cast<double>(ns) * 1e-9));
  }
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Row {
  int clients = 0;
  bool scans = false;
  double cpu_percent = 0;
  double median_ms = 0, p95_ms = 0, max_ms = 0;
  std::uint64_t frames = 0, tf_frames = 0;
};

Row measure(int clients, bool scans, const std::string& profile) {
  const int domain = swarm::dds::claimFreeDomain(200, 229);  // (above 229 the ports of 67 participants pass 65535)
  const swarm::Scenario sc = sixteen();
  swarm::ChildProcess::Options o;
  o.capture_stdout = true;
  swarm::ChildProcess view({swarm::executableDir() + "/swarm-view", "--domain", std::to_string(domain), "--port", "0",
                            "--qos-profile", profile, "--log-level", "warn"},
                           o);
  int port = 0;
  static const std::regex served(R"(http://127\.0\.0\.1:(\d+)/)");
  while (auto line = view.readLine(std::chrono::seconds(20))) {
    std::smatch m;
    if (std::regex_search(*line, m, served)) {
      port = std::stoi(m[1]);
      break;
    }
  }
  if (port == 0) throw std::runtime_error("swarm-view did not start");
  std::atomic<bool> stop{false};
  std::thread load([&] { publish(domain, sc, stop); });
  std::vector<std::unique_ptr<Viewer>> viewers;
  for (int i = 0; i < clients; ++i) viewers.push_back(std::make_unique<Viewer>(port, scans));
  std::this_thread::sleep_for(std::chrono::duration<double>(kWarmUp));
  for (auto& v : viewers) {
    std::lock_guard<std::mutex> lock(v->mutex);
    v->measuring = true;
  }
  const double cpu0 = cpuSeconds(view.pid());
  const auto t0 = Steady::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(kSeconds));
  const double wall = std::chrono::duration<double>(Steady::now() - t0).count();
  const double cpu = cpuSeconds(view.pid()) - cpu0;
  Row r;
  r.clients = clients;
  r.scans = scans;
  r.cpu_percent = 100.0 * cpu / wall;
  std::vector<double> all;
  for (auto& v : viewers) {
    std::lock_guard<std::mutex> lock(v->mutex);
    v->measuring = false;
    all.insert(all.end(), v->latencies_ms.begin(), v->latencies_ms.end());
    r.frames += v->frames;
  }
  r.tf_frames = all.size();
  r.median_ms = quantile(all, 0.5);
  r.p95_ms = quantile(all, 0.95);
  r.max_ms = quantile(all, 1.0);
  viewers.clear();
  stop = true;
  load.join();
  view.stop();
  return r;
}

}  // namespace

int main() {
  // The bridge's default profile under swarm-launch --view (UDP: a killed viewer leaves no shared memory).
  const char* profile = std::getenv("VIEW_PROFILE") != nullptr ? std::getenv("VIEW_PROFILE") : "localhost-udp";
  std::printf("swarm-view at %d vehicles (ground truth 100 Hz, fleet 20 Hz, scans 10 Hz, plans 2 Hz each; profile "
              "%s), %.0f s per row\n",
              kVehicles, profile, kSeconds);
  std::printf("%8s %6s %12s %14s %11s %11s %10s %10s\n", "clients", "scans", "CPU [%core]", "latency median",
              "p95 [ms]", "max [ms]", "frames", "tf frames");
  const std::pair<int, bool> rows[] = {{0, false}, {1, false}, {1, true}, {5, false}};
  for (const auto& [clients, scans] : rows) {
    const Row r = measure(clients, scans, profile);
    std::printf("%8d %6s %12.2f %11.2f ms %11.2f %11.2f %10llu %10llu\n", r.clients, r.scans ? "yes" : "no",
                r.cpu_percent, r.median_ms, r.p95_ms, r.max_ms, static_cast<unsigned long long>(r.frames),
                static_cast<unsigned long long>(r.tf_frames));
    std::fflush(stdout);
  }
  std::printf("targets: CPU <= 5 %% of a core, latency median <= 20 ms (from swarm/fleet's write to the /tf frame);\n"
              "a client is the page: /world /vehicles /plans /tf /events /summary /view/client, and /scans when "
              "its box is ticked\n");
  return 0;
}
