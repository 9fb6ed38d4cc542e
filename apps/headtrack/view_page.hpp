// The `--view [HOST:]PORT` option of the commands that serve the live page (track, view), and the wait
// after a run while the page stays up.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "engine/view/server.hpp"

namespace headtrack::app {

// Adds --view to `cmd`; given alone it is 127.0.0.1:8080 (loopback: another machine only with an
// explicit host, e.g. --view 0.0.0.0:8080).
CLI::Option* add_view_option(CLI::App* cmd, std::string& view);

// The address of a --view value; UsageError (exit 2) naming --view when it is malformed.
engine::view::Address view_address(const std::string& value);

// Prints `what` and the page's address, then waits for Ctrl-C or SIGTERM.
void serve_until_interrupted(const std::string& what, const std::string& url);

}  // namespace headtrack::app
