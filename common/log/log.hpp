#pragma once
// Process-wide logging on spdlog: one line per event, "[wall time] [process] [level] message".

#include <spdlog/spdlog.h>

#include <string>

namespace swarm::log {

// Sets the process name shown in every line and the level ("trace", "debug", "info", "warn", "error").
// Throws std::invalid_argument for an unknown level.
void init(const std::string& process_name, const std::string& level = "info");

}  // namespace swarm::log
