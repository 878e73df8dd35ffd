// clothloop: visually guided cloth flattening in simulation, headless.
// Exit codes: 0 ok, 1 runtime failure, 2 bad input (the message names what and where).

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "app/commands.h"
#include "clothloop/core/errors.h"
#include "clothloop/sim/simulator.h"

int main(int argc, char** argv) {
  using namespace clothloop;
  CLI::App app{"clothloop: simulated robotic cloth flattening (Bullet cloth, OSMesa depth camera, "
               "wrinkle perception, greedy flattening planner)"};
  app.require_subcommand(1);
  app::GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print only errors");
  app.add_flag("-v,--verbose", global.verbose, "Print debugging detail");
  app.add_option_function<int>(
         "--threads", [](int threads) { set_step_threads(threads); },
         "Threads a simulation step uses for its self-collision broad phases (default: CLOTHLOOP_THREADS, "
         "else the cores, at most 4); results are the same for any count")
      ->check(CLI::Range(1, 8))
      ->trigger_on_parse();
  app.fallthrough();

  app::add_sim_commands(app, global);
  app::add_flatten_commands(app, global);
  app::add_bench_command(app, global);
  app::add_suite_command(app, global);
  app::add_compare_command(app, global);
  app::add_render_command(app, global);
  app::add_perceive_command(app, global);

  try {
    step_threads();  // a malformed CLOTHLOOP_THREADS is bad input: say so before any work
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const InputError& e) {
    std::cerr << "clothloop: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "clothloop: failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
