// The `cascade` command: parses the command line, runs one subcommand, and turns errors into
// one clear line on stderr and a non-zero exit code.
#include <cstdio>
#include <exception>

#include "cascade/core/error.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Cascade: grid-based contact detection and particle simulation", "cascade"};
  app.set_version_flag("--version", "cascade 0.1.0");
  app.require_subcommand(0, 1);
  cascade::app::Action action;
  cascade::app::add_run_command(app, action);
  cascade::app::add_neighbors_command(app, action);
  cascade::app::add_bench_command(app, action);
  cascade::app::add_render_command(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!action) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  }
  try {
    return action();
  } catch (const cascade::Error& e) {
    std::fprintf(stderr, "cascade: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "cascade: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cascade: internal error: %s\n", e.what());
    return 3;
  }
}
