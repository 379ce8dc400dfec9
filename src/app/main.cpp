// The `cascade` command: parses the command line, runs one subcommand, and turns errors into
// one clear line on stderr and a non-zero exit code.
#include <cstdio>
#include <exception>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/parallel/processes.hpp"
#include "commands.hpp"

namespace {

// Under mpirun: an error stops every process (the others may wait in a collective call).
int failed(int status) {
  std::fflush(stderr);
  std::fflush(stdout);
  cascade::abort_processes(status);
  cascade::finalize_processes();
  return status;
}

// "simd_target avx512 (this CPU runs: scalar avx2 avx512)": the kernels' target, chosen once.
std::string simd_description() {
  std::string s = std::string("simd_target ") + cascade::simd::target_name(cascade::simd::active_target()) + " (this CPU runs:";
  for (cascade::simd::Target t : cascade::simd::supported_targets()) s += std::string(" ") + cascade::simd::target_name(t);
  return s + (cascade::simd::kDispatch ? ")" : "; one target compiled in)");
}

}  // namespace

int main(int argc, char** argv) {
  cascade::init_processes(argc, argv);
  // The SIMD target first: a CASCADE_SIMD the CPU cannot honour stops here, named.
  std::string simd;
  try {
    simd = simd_description();
  } catch (const cascade::Error& e) {
    std::fprintf(stderr, "cascade: error: %s\n", e.what());
    return failed(2);
  }
  CLI::App app{"Cascade: grid-based contact detection and particle simulation", "cascade"};
  // The project's version (CMakeLists.txt), the SIMD target and the GPU backend.
  app.set_version_flag("--version", "cascade " CASCADE_VERSION "\n" + simd + "\n" + cascade::gpu::description());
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
  const std::string rank = cascade::process_count() > 1 ? " (process " + std::to_string(cascade::process_rank()) + ")" : "";
  try {
    const int status = action();
    cascade::finalize_processes();
    return status;
  } catch (const cascade::CollectiveError& e) {
    // Every process has it: each says why before the first to finish ends the others.
    std::fprintf(stderr, "cascade: error%s: %s\n", rank.c_str(), e.what());
    std::fflush(stderr);
    (void)cascade::on_any_process(true);
    return failed(1);
  } catch (const cascade::Error& e) {
    std::fprintf(stderr, "cascade: error%s: %s\n", rank.c_str(), e.what());
    return failed(1);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "cascade: error%s: out of memory\n", rank.c_str());
    return failed(1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cascade: internal error%s: %s\n", rank.c_str(), e.what());
    return failed(3);
  }
}
