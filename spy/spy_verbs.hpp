#pragma once
// swarm-spy's verbs, each a function of its arguments (spy_args.hpp): participants, topics, echo, hz, bw and
// info inspect a live swarm through the DDS side (spy_node.hpp), record writes what it hears to MCAP
// (recorder.hpp), play writes a recording back onto a domain.

#include "spy/spy_args.hpp"

namespace swarm::spy {

// Carries the verb out until it is done or SIGINT / SIGTERM. Exit status: 0; 1 when nothing arrived within
// --timeout (echo), nothing was measured (hz, bw) or a played sample was refused; 2 on bad arguments or a bad
// file; 1 for a DDS error (not the input's fault).
int runSpy(const SpyArgs& args);

}  // namespace swarm::spy
