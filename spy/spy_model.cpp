#include "spy/spy_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>

namespace swarm::spy {
namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// Sort key of a role: world, agents by id, launcher, spies, unknown.
std::tuple<int, long, std::string> roleOrder(const ParticipantInfo& p) {
  const std::string role = roleOf(p.name);
  if (role == "world") return {0, 0, p.name};
  if (role.rfind("agent ", 0) == 0) return {1, std::stol(role.substr(6)), p.name};
  if (role == "launcher") return {2, 0, p.name};
  if (role == "spy" || role == "view") return {3, 0, p.name};
  return {4, 0, p.name};
}

std::string scalarText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) return std::isnan(d) ? ".nan" : (d > 0 ? ".inf" : "-.inf");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", d);
    return buf;
  }
  return v.dump();
}

void yaml(const nlohmann::json& v, int indent, std::ostringstream& out) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) {
      const nlohmann::json& child = it.value();
      if ((child.is_object() && !child.empty()) ||
          (child.is_array() && !child.empty() && !child.front().is_primitive())) {
        out << pad << it.key() << ":\n";
        yaml(child, indent + 2, out);
      } else if (child.is_array()) {
        out << pad << it.key() << ": [";
        for (std::size_t i = 0; i < child.size(); ++i) out << (i ? ", " : "") << scalarText(child[i]);
        out << "]\n";
      } else {
        out << pad << it.key() << ": " << (child.is_object() ? "{}" : scalarText(child)) << "\n";
      }
    }
  } else if (v.is_array()) {
    for (const nlohmann::json& item : v) {
      if (item.is_object()) {
        std::ostringstream inner;
        yaml(item, indent + 2, inner);
        std::string text = inner.str();
        // "- " replaces the first line's indentation.
        if (text.size() >= static_cast<std::size_t>(indent) + 2)
          text.replace(static_cast<std::size_t>(indent), 2, "- ");
        out << text;
      } else {
        out << pad << "- " << scalarText(item) << "\n";
      }
    }
  } else {
    out << pad << scalarText(v) << "\n";
  }
}

}  // namespace

const char* livenessName(Liveness l) {
  switch (l) {
    case Liveness::kAlive:
      return "alive";
    case Liveness::kLost:
      return "lost";
    case Liveness::kLeft:
      return "left";
  }
  return "?";
}

std::string roleOf(const std::string& name) {
  if (name == "swarm-world") return "world";
  if (name == "swarm-launch") return "launcher";
  if (name.rfind("swarm-spy", 0) == 0) return "spy";
  if (name == "swarm-view") return "view";
  const std::string agent = "swarm-agent-";
  if (name.rfind(agent, 0) == 0 && name.size() > agent.size() &&
      std::all_of(name.begin() + static_cast<std::ptrdiff_t>(agent.size()), name.end(),
                  [](char c) { return c >= '0' && c <= '9'; })) {
    return "agent " + std::to_string(std::stoul(name.substr(agent.size())));
  }
  return "unknown";
}

std::string participantsTable(std::vector<ParticipantInfo> ps) {
  std::sort(ps.begin(), ps.end(),
            [](const ParticipantInfo& a, const ParticipantInfo& b) { return roleOrder(a) < roleOrder(b); });
  std::ostringstream out;
  char line[320];
  std::snprintf(line, sizeof line, "%-10s %-20s %-16s %8s %-6s %-8s %-12s %s\n", "role", "name", "host", "pid", "state",
                "lease", "speaks for", "guid");
  out << line;
  std::map<std::uint32_t, std::vector<const ParticipantInfo*>> speakers;  // live ones, by agent id
  std::vector<std::string> warnings;
  for (const ParticipantInfo& p : ps) {
    std::string ids;
    for (const std::uint32_t id : p.speaks_for) {
      ids += (ids.empty() ? "" : ",") + std::to_string(id);
      if (p.liveness == Liveness::kAlive) speakers[id].push_back(&p);
      if (roleOf(p.name) != "agent " + std::to_string(id)) {
        warnings.push_back("participant " + p.guid + " ('" + p.name + "') speaks for agent " + std::to_string(id) +
                           ", which its name does not claim");
      }
    }
    std::snprintf(line, sizeof line, "%-10s %-20s %-16s %8s %-6s %-8s %-12s %s\n", roleOf(p.name).c_str(),
                  p.name.c_str(), p.host.empty() ? "-" : p.host.c_str(),
                  p.pid >= 0 ? std::to_string(p.pid).c_str() : "-", livenessName(p.liveness),
                  (fmt("%.3g", p.lease_s) + " s").c_str(), ids.empty() ? "-" : ids.c_str(), p.guid.c_str());
    out << line;
  }
  for (const auto& [id, who] : speakers) {
    if (who.size() < 2) continue;
    std::string names;
    for (const ParticipantInfo* p : who) names += (names.empty() ? "" : ", ") + p->guid + " ('" + p->name + "')";
    warnings.push_back("agent " + std::to_string(id) + " is spoken for by " + std::to_string(who.size()) +
                       " live participants: " + names +
                       "; the swarm keeps to the first that spoke and drops the others' samples");
  }
  for (const std::string& w : warnings) out << "warning: " << w << "\n";
  return out.str();
}

std::vector<TopicSummary> summarizeTopics(const std::vector<EndpointInfo>& endpoints,
                                          const std::map<std::string, double>& rates_hz) {
  std::map<std::string, TopicSummary> by_topic;
  for (const EndpointInfo& e : endpoints) {
    TopicSummary& t = by_topic[e.topic];
    t.topic = e.topic;
    if (t.type.empty()) t.type = e.type;
    (e.writer ? t.writers : t.readers) += 1;
  }
  std::vector<TopicSummary> out;
  for (auto& [name, t] : by_topic) {
    if (auto it = rates_hz.find(name); it != rates_hz.end()) t.rate_hz = it->second;
    out.push_back(t);
  }
  return out;
}

std::string topicsTable(const std::vector<TopicSummary>& topics) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %-24s %7s %7s %10s\n", "topic", "type", "writers", "readers", "rate [Hz]");
  out << line;
  for (const TopicSummary& t : topics) {
    std::snprintf(line, sizeof line, "%-22s %-24s %7d %7d %10s\n", t.topic.c_str(), t.type.c_str(), t.writers,
                  t.readers, t.rate_hz ? fmt("%.1f", *t.rate_hz).c_str() : "-");
    out << line;
  }
  return out.str();
}

std::string infoText(const std::string& topic, const std::vector<EndpointInfo>& endpoints, bool verbose) {
  std::ostringstream out;
  std::string type;
  int writers = 0, readers = 0;
  for (const EndpointInfo& e : endpoints) {
    if (e.topic != topic) continue;
    if (type.empty()) type = e.type;
    (e.writer ? writers : readers) += 1;
  }
  out << "topic: " << topic << "\ntype: " << (type.empty() ? "-" : type) << "\nwriters: " << writers
      << "\nreaders: " << readers << "\n";
  for (bool writer : {true, false}) {
    for (const EndpointInfo& e : endpoints) {
      if (e.topic != topic || e.writer != writer) continue;
      out << "\n" << (writer ? "writer" : "reader") << " of " << e.participant << "\n";
      if (verbose) out << "  guid: " << e.guid << "\n";
      out << "  reliability: " << e.reliability << "\n  durability: " << e.durability << "\n  history: " << e.history
          << "\n  deadline: " << e.deadline << "\n  liveliness: " << e.liveliness
          << "\n  partitions: " << (e.partitions.empty() ? "(default)" : e.partitions)
          << "\n  ownership: " << e.ownership << "\n";
      if (verbose) {
        out << "  locators:";
        for (const std::string& l : e.locators) out << " " << l;
        out << "\n";
      }
    }
  }
  return out.str();
}

void RateMeter::add(std::uint32_t key, double t, std::size_t bytes) {
  Series& s = by_key_[key];
  s.t.push_back(t);
  s.bytes += bytes;
  all_.t.push_back(t);
  all_.bytes += bytes;
}

RateStats RateMeter::stats(const Series& s) {
  RateStats r;
  r.count = s.t.size();
  if (r.count == 0) return r;
  r.mean_bytes = static_cast<double>(s.bytes) / static_cast<double>(r.count);
  if (r.count < 2) return r;
  std::vector<double> t = s.t;
  std::sort(t.begin(), t.end());
  const double span = t.back() - t.front();
  if (span <= 0) return r;
  r.rate_hz = static_cast<double>(r.count - 1) / span;
  // Bytes per second over the span: the first sample's bytes opened it.
  r.bytes_per_s = (static_cast<double>(s.bytes) - r.mean_bytes) / span;
  double sum = 0, sum2 = 0;
  r.min_s = 1e18;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double d = t[i] - t[i - 1];
    r.min_s = std::min(r.min_s, d);
    r.max_s = std::max(r.max_s, d);
    sum += d;
    sum2 += d * d;
  }
  const double n = static_cast<double>(t.size() - 1);
  r.std_s = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
  return r;
}

RateStats RateMeter::total() const {
  RateStats r = stats(all_);
  // Rates add up per agent: a writer that matched late would dilute a rate taken over the merged arrivals.
  if (by_key_.size() > 1) {
    r.rate_hz = 0.0;
    r.bytes_per_s = 0.0;
    for (const auto& [key, s] : by_key_) {
      const RateStats k = stats(s);
      r.rate_hz += k.rate_hz;
      r.bytes_per_s += k.bytes_per_s;
    }
  }
  return r;
}

std::map<std::uint32_t, RateStats> RateMeter::perKey() const {
  std::map<std::uint32_t, RateStats> out;
  for (const auto& [key, s] : by_key_) out[key] = stats(s);
  return out;
}

std::string hzTable(const RateMeter& meter) {
  std::ostringstream out;
  char line[200];
  std::snprintf(line, sizeof line, "%-8s %8s %10s %10s %10s %10s\n", "agent", "samples", "rate [Hz]", "min [s]",
                "max [s]", "std [s]");
  out << line;
  auto row = [&](const std::string& who, const RateStats& s) {
    std::snprintf(line, sizeof line, "%-8s %8zu %10.2f %10.4f %10.4f %10.5f\n", who.c_str(), s.count, s.rate_hz,
                  s.min_s, s.max_s, s.std_s);
    out << line;
  };
  for (const auto& [key, s] : meter.perKey()) row(std::to_string(key), s);
  row("total", meter.total());
  return out.str();
}

std::string bwTable(const RateMeter& meter) {
  std::ostringstream out;
  char line[200];
  std::snprintf(line, sizeof line, "%-8s %8s %12s %12s\n", "agent", "samples", "B/s", "mean [B]");
  out << line;
  auto row = [&](const std::string& who, const RateStats& s) {
    std::snprintf(line, sizeof line, "%-8s %8zu %12.0f %12.0f\n", who.c_str(), s.count, s.bytes_per_s, s.mean_bytes);
    out << line;
  };
  for (const auto& [key, s] : meter.perKey()) row(std::to_string(key), s);
  row("total", meter.total());
  return out.str();
}

nlohmann::json summarized(const nlohmann::json& v, std::size_t max_items) {
  if (v.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = v.begin(); it != v.end(); ++it) out[it.key()] = summarized(it.value(), max_items);
    return out;
  }
  if (!v.is_array()) return v;
  if (v.size() <= max_items) {
    nlohmann::json out = nlohmann::json::array();
    for (const nlohmann::json& item : v) out.push_back(summarized(item, max_items));
    return out;
  }
  nlohmann::json s = {{"length", v.size()}};
  nlohmann::json first = nlohmann::json::array();
  for (std::size_t i = 0; i < 3; ++i) first.push_back(summarized(v[i], max_items));
  s["first"] = first;
  if (std::all_of(v.begin(), v.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
    double lo = 1e300, hi = -1e300;
    for (const nlohmann::json& x : v) {
      lo = std::min(lo, x.get<double>());
      hi = std::max(hi, x.get<double>());
    }
    s["min"] = lo;
    s["max"] = hi;
  }
  return s;
}

std::optional<nlohmann::json> field(const nlohmann::json& sample, const std::string& path) {
  const nlohmann::json* at = &sample;
  std::stringstream in(path);
  std::string part;
  while (std::getline(in, part, '.')) {
    if (at->is_object()) {
      const auto it = at->find(part);
      if (it == at->end()) return std::nullopt;
      at = &*it;
    } else if (at->is_array() && !part.empty() && std::all_of(part.begin(), part.end(), ::isdigit)) {
      const std::size_t i = std::stoul(part);
      if (i >= at->size()) return std::nullopt;
      at = &(*at)[i];
    } else {
      return std::nullopt;
    }
  }
  return *at;
}

std::string toYaml(const nlohmann::json& value) {
  std::ostringstream out;
  yaml(value, 0, out);
  return out.str();
}

}  // namespace swarm::spy
