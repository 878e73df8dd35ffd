// The subcommands of the `clothloop` program; each lives in its own *_command.cpp.
#pragma once

#include <CLI/CLI.hpp>

namespace clothloop::app {

/// Options every subcommand shares.
struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
};

void add_sim_commands(CLI::App& app, const GlobalOptions& global);  // crumple, simulate, inspect
void add_flatten_commands(CLI::App& app, const GlobalOptions& global);  // flatten, run, calibrate
void add_bench_command(CLI::App& app, const GlobalOptions& global);     // bench
void add_suite_command(CLI::App& app, const GlobalOptions& global);     // suite make
void add_compare_command(CLI::App& app, const GlobalOptions& global);   // compare
void add_render_command(CLI::App& app, const GlobalOptions& global);  // render
void add_perceive_command(CLI::App& app, const GlobalOptions& global);  // perceive

}  // namespace clothloop::app
