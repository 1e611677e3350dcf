#pragma once
// Timing statistics of one stage: exact count, total and max, plus a log-spaced histogram (20 bins per
// decade from 1 us to 10 s, i.e. quantiles within ~6 %) that travels in swarm/status and can be merged
// across agents by the world's report.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <ctime>

namespace swarm {

class TimingStats {
 public:
  static constexpr int kBins = 140;
  static constexpr double kMinMs = 1e-3;    // lower edge of bin 0 [ms]
  static constexpr double kBinsPerDecade = 20.0;

  void add(double ms) {
    if (!(ms >= 0.0)) return;  // NaN or negative: not a duration
    ++count_;
    total_ms_ += ms;
    max_ms_ = std::max(max_ms_, ms);
    ++bins_[static_cast<std::size_t>(binOf(ms))];
  }
  void merge(const TimingStats& other) {
    count_ += other.count_;
    total_ms_ += other.total_ms_;
    max_ms_ = std::max(max_ms_, other.max_ms_);
    for (int i = 0; i < kBins; ++i) bins_[static_cast<std::size_t>(i)] += other.bins_[static_cast<std::size_t>(i)];
  }

  std::uint64_t count() const { return count_; }
  double totalMs() const { return total_ms_; }
  double maxMs() const { return max_ms_; }
  double meanMs() const { return count_ ? total_ms_ / static_cast<double>(count_) : 0.0; }
  // The q-quantile (0..1) at the geometric centre of its bin, never above the exact max; 0 with no samples.
  double quantileMs(double q) const {
    if (count_ == 0) return 0.0;
    const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(count_ - 1);
    std::uint64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins_[static_cast<std::size_t>(i)];
      if (static_cast<double>(seen) > rank) return std::min(max_ms_, binCentre(i));
    }
    return max_ms_;
  }

  const std::array<std::uint32_t, kBins>& bins() const { return bins_; }
  // Rebuilds from transported fields (the receiver validates sizes and finiteness first).
  static TimingStats fromParts(std::uint64_t count, double total_ms, double max_ms,
                               const std::array<std::uint32_t, kBins>& bins) {
    TimingStats s;
    s.count_ = count;
    s.total_ms_ = total_ms;
    s.max_ms_ = max_ms;
    s.bins_ = bins;
    return s;
  }

  static int binOf(double ms) {
    if (ms <= kMinMs) return 0;
    const int b = static_cast<int>(std::floor(std::log10(ms / kMinMs) * kBinsPerDecade));
    return std::clamp(b, 0, kBins - 1);
  }
  static double binCentre(int bin) { return kMinMs * std::pow(10.0, (bin + 0.5) / kBinsPerDecade); }

 private:
  std::uint64_t count_ = 0;
  double total_ms_ = 0.0;
  double max_ms_ = 0.0;
  std::array<std::uint32_t, kBins> bins_{};
};

// CPU time of the calling thread [ms]: what a stage costs, independent of how loaded the machine is.
inline double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace swarm
