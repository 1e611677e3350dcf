// swarm_link_shaper: what `tc qdisc add dev eth0 root netem delay D J loss P` does, for kernels built without
// netem. Run inside a network namespace whose outgoing packets an iptables rule hands to NFQUEUE queue N
// (`iptables -A OUTPUT -o eth0 -j NFQUEUE --queue-num N --queue-bypass`); it holds each packet for a delay
// drawn uniformly from [D - J, D + J] (packets may overtake each other, as with netem's jitter) and drops a
// fraction P of them, seeded. Only packet metadata crosses into user space. It prints "ready" once bound, and
// on SIGTERM / SIGINT lets every held packet go, prints how many packets it delayed and dropped, and exits 0.
//   swarm_link_shaper --queue N --delay-ms D [--jitter-ms J] [--loss P] [--seed S]
#include <arpa/inet.h>
#include <linux/netfilter.h>
#include <linux/netlink.h>
#include <poll.h>
#include <sys/socket.h>

#include <libnetfilter_queue/libnetfilter_queue.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <queue>
#include <random>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct Held {
  Clock::time_point due;
  std::uint32_t id;
  bool operator>(const Held& o) const { return due > o.due; }
};

struct Shaper {
  double delay_ms = 0, jitter_ms = 0, loss = 0;
  std::mt19937_64 rng;
  std::priority_queue<Held, std::vector<Held>, std::greater<>> held;
  nfq_q_handle* queue = nullptr;
  long long delayed = 0, dropped = 0;

  void release(std::uint32_t id) { nfq_set_verdict(queue, id, NF_ACCEPT, 0, nullptr); }
  void arrived(std::uint32_t id) {
    if (loss > 0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng) < loss) {
      nfq_set_verdict(queue, id, NF_DROP, 0, nullptr);
      ++dropped;
      return;
    }
    const double ms = std::uniform_real_distribution<double>(delay_ms - jitter_ms, delay_ms + jitter_ms)(rng);
    held.push({Clock::now() + std::chrono::microseconds(static_cast<long long>(ms * 1000.0)), id});
    ++delayed;
  }
  // Releases what is due; returns the poll timeout until the next one [ms] (-1: nothing held).
  int releaseDue() {
    const auto now = Clock::now();
    while (!held.empty() && held.top().due <= now) {
      release(held.top().id);
      held.pop();
    }
    if (held.empty()) return -1;
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(held.top().due - now).count();
    return static_cast<int>(wait);
  }
};

int onPacket(nfq_q_handle*, nfgenmsg*, nfq_data* data, void* self) {
  const nfqnl_msg_packet_hdr* header = nfq_get_msg_packet_hdr(data);
  if (header != nullptr) static_cast<Shaper*>(self)->arrived(ntohl(header->packet_id));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm_link_shaper: netem-like delay, jitter and loss on an NFQUEUE queue");
  int queue_num = 0;
  std::uint64_t seed = 1;
  Shaper shaper;
  app.add_option("--queue", queue_num, "NFQUEUE queue number")->required()->check(CLI::Range(0, 65535));
  app.add_option("--delay-ms", shaper.delay_ms, "mean delay [ms]")->required()->check(CLI::Range(0.0, 10000.0));
  app.add_option("--jitter-ms", shaper.jitter_ms, "uniform jitter around the delay [ms]")
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--loss", shaper.loss, "fraction of packets dropped")->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", seed, "random seed");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (shaper.jitter_ms > shaper.delay_ms) {
    std::fprintf(stderr, "swarm_link_shaper: --jitter-ms %.1f exceeds --delay-ms %.1f\n", shaper.jitter_ms,
                 shaper.delay_ms);
    return 2;
  }
  shaper.rng.seed(seed);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);

  nfq_handle* handle = nfq_open();
  if (handle == nullptr) {
    std::fprintf(stderr, "swarm_link_shaper: nfq_open: %s (needs root)\n", std::strerror(errno));
    return 1;
  }
  shaper.queue = nfq_create_queue(handle, static_cast<std::uint16_t>(queue_num), &onPacket, &shaper);
  if (shaper.queue == nullptr) {
    std::fprintf(stderr, "swarm_link_shaper: cannot bind queue %d: %s\n", queue_num, std::strerror(errno));
    nfq_close(handle);
    return 1;
  }
  nfq_set_mode(shaper.queue, NFQNL_COPY_META, 0);
  nfq_set_queue_maxlen(shaper.queue, 1 << 16);
  const int fd = nfq_fd(handle);
  const int on = 1;
  setsockopt(fd, SOL_NETLINK, NETLINK_NO_ENOBUFS, &on, sizeof on);
  nfnl_rcvbufsiz(nfq_nfnlh(handle), 16 << 20);
  std::printf("ready\n");
  std::fflush(stdout);

  std::vector<char> buf(1 << 16);
  while (!g_stop) {
    pollfd p{fd, POLLIN, 0};
    const int timeout = shaper.releaseDue();
    const int n = poll(&p, 1, timeout < 0 ? 200 : timeout);
    if (n > 0 && (p.revents & POLLIN) != 0) {
      const ssize_t got = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
      if (got > 0) nfq_handle_packet(handle, buf.data(), static_cast<int>(got));
    }
  }
  while (!shaper.held.empty()) {
    shaper.release(shaper.held.top().id);
    shaper.held.pop();
  }
  std::printf("delayed %lld packets, dropped %lld\n", shaper.delayed, shaper.dropped);
  nfq_destroy_queue(shaper.queue);
  nfq_close(handle);
  return 0;
}
