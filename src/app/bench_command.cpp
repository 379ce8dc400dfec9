#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "cascade/parallel/processes.hpp"
#include "dem_bench.hpp"
#include "grid_bench.hpp"
#include "mesh_bench.hpp"
#include "model_bench.hpp"
#include "narrowphase_bench.hpp"
#include "cascade/core/simd_targets.hpp"
#include "frame_bench.hpp"
#include "render_bench.hpp"
#include "render_frames.hpp"

namespace cascade::app {

namespace {

// Every benchmark names the SIMD target its kernels ran on (core/simd_targets.hpp): first key
// of the JSON object, last line of the text.
std::string with_simd_target(const std::string& json) {
  return "{\"simd_target\": \"" + std::string(simd::target_name(simd::active_target())) + "\", " + json.substr(1);
}
std::string simd_line() { return std::string("simd target: ") + simd::target_name(simd::active_target()) + "\n"; }

struct GridOptions {
  bench::GridBenchOptions bench;
  bool json = false;
  bool no_peers = false;
};

int run_bench_grid(GridOptions o) {
  o.bench.peers = !o.no_peers;
  const bench::GridBenchResult r = bench::run_grid_bench(o.bench);
  const std::string text = o.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  if (!r.pairs_agree()) {
    std::fprintf(stderr, "cascade bench grid: the pair counts of the methods disagree\n");
    return 1;
  }
  return 0;
}
struct DemOptions {
  bench::DemBenchOptions bench;
  bool json = false;
  bool print_scene = false;
};

int run_bench_dem(const DemOptions& o) {
  if (o.print_scene) {
    std::fputs(bench::dem_bench_scene(o.bench.n, o.bench.steps).c_str(), stdout);
    return 0;
  }
  const bench::DemBenchResult r = bench::run_dem_bench(o.bench);
  const std::string text = o.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  if (process_rank() == 0) std::fputs(text.c_str(), stdout);
  return 0;
}
struct ModelOptions {
  bench::ModelBenchOptions bench;
  bool json = false;
};

int run_bench_model(const ModelOptions& o) {
  const bench::ModelBenchResult r = bench::run_model_bench(o.bench);
  const std::string text = o.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  return 0;
}

struct RenderBenchCommand {
  bench::RenderBenchOptions bench;
  std::string size = "1280x720";
  bool json = false;
};

int run_bench_render(RenderBenchCommand c) {
  RenderOptions size;
  parse_size(c.size, size);
  c.bench.width = size.width, c.bench.height = size.height;
  const bench::RenderBenchResult r = bench::run_render_bench(c.bench);
  const std::string text = c.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  return 0;
}

struct FrameBenchCommand {
  bench::FrameBenchOptions bench;
  bool json = false;
};

int run_bench_frames(const FrameBenchCommand& c) {
  const bench::FrameBenchResult r = bench::run_frame_bench(c.bench);
  const std::string text = c.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  return 0;
}

struct NarrowphaseOptions {
  bench::NarrowphaseBenchOptions bench;
  bool json = false;
};

int run_bench_narrowphase(const NarrowphaseOptions& o) {
  const bench::NarrowphaseBenchResult r = bench::run_narrowphase_bench(o.bench);
  const std::string text = o.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  return 0;
}
struct MeshOptions {
  bench::MeshBenchOptions bench;
  bool json = false;
};

int run_bench_mesh(const MeshOptions& o) {
  const bench::MeshBenchResult r = bench::run_mesh_bench(o.bench);
  const std::string text = o.json ? with_simd_target(bench::to_json(r)) + "\n" : bench::to_text(r) + simd_line();
  std::fputs(text.c_str(), stdout);
  return 0;
}
}  // namespace

void add_bench_command(CLI::App& app, Action& action) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks with figures to compare against peers");
  bench->require_subcommand(1);

  auto g = std::make_shared<GridOptions>();
  CLI::App* grid = bench->add_subcommand(
      "grid", "Uniform grid build and pair enumeration against brute force, nanoflann and a "
              "simple cell list, on points at 1.43 per cutoff^3 (about 6 neighbours each)");
  grid->add_option("--n", g->bench.n, "number of points (default 1000000)")->check(CLI::PositiveNumber);
  grid->add_option("--distribution", g->bench.distribution,
                   "uniform | clustered (points, fixed cutoff) | polydisperse | powerlaw (spheres, pairs "
                   "within r_i + r_j); default uniform")
      ->check(CLI::IsMember({"uniform", "clustered", "polydisperse", "powerlaw"}));
  grid->add_option("--ratio", g->bench.ratio, "polydisperse/powerlaw: largest over smallest radius (default 10)")
      ->check(CLI::Range(1.0, 1e6));
  grid->add_option("--broadphase", g->bench.broadphase, "polydisperse/powerlaw: uniform | multilevel (default uniform)")
      ->check(CLI::IsMember({"uniform", "multilevel"}));
  grid->add_option("--threads", g->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  grid->add_option("--repeat", g->bench.repeat, "repetitions per grid timing, median reported (default 5)")
      ->check(CLI::PositiveNumber);
  grid->add_option("--seed", g->bench.seed, "seed of the point generator (default 1)");
  grid->add_option("--brute-force-max", g->bench.brute_force_max_n,
                   "run brute force only up to this many points (default 20000)");
  grid->add_flag("--no-peers", g->no_peers, "skip nanoflann and the simple cell list");
  grid->add_option("--movers", g->bench.movers,
                   "uniform/clustered: also time a rebuild after this fraction of the sorted points moved, "
                   "repairing the previous order against a full counting sort")
      ->check(CLI::Range(0.0, 1.0));
  grid->add_flag("--json", g->json, "print one JSON object");
  grid->callback([g, &action] { action = [g] { return run_bench_grid(*g); }; });

  auto d = std::make_shared<DemOptions>();
  CLI::App* dem = bench->add_subcommand(
      "dem", "Sphere DEM steps per second on the standard scene: N spheres of radius 1 mm "
             "(Hertz-Mindlin, e = 0.5, mu = 0.5) in a dense box settling under gravity");
  dem->add_option("--n", d->bench.n, "number of spheres (default 100000)")->check(CLI::PositiveNumber);
  dem->add_option("--steps", d->bench.steps, "timed steps (default 1000)")->check(CLI::PositiveNumber);
  dem->add_option("--settle", d->bench.settle_steps, "untimed steps before (default 1000)");
  dem->add_option("--threads", d->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  dem->add_option("--ratio", d->bench.ratio, "large over small radius: a few large spheres among the small (default 1)")
      ->check(CLI::Range(1.0, 1e4));
  dem->add_option("--broadphase", d->bench.broadphase, "uniform | multilevel (default uniform)")
      ->check(CLI::IsMember({"uniform", "multilevel"}));
  dem->add_option("--strategy", d->bench.strategy, "parallel force loop: spatial (owner computes) | pairs "
                                                  "(each pair once, then summed); default spatial")
      ->check(CLI::IsMember({"spatial", "pairs"}));
  dem->add_flag("--rebuild-every-step", d->bench.rebuild_every_step,
                "rebuild the grid and the neighbour list every step, no skin (the Verlet list's baseline)");
  dem->add_option("--wall", d->bench.wall, "the floor: plane | mesh (a triangulated mesh wall; spheres against STL "
                                           "geometry), default plane")
      ->check(CLI::IsMember({"plane", "mesh"}));
  dem->add_option("--triangles", d->bench.triangles, "--wall mesh: about this many triangles in the floor (default 100000)")
      ->check(CLI::PositiveNumber);
  dem->add_option("--device", d->bench.device, "cpu | gpu: the steps on the GPU backend (docs/gpu.md; default cpu)")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  dem->add_flag("--json", d->json, "print one JSON object");
  dem->add_flag("--print-scene", d->print_scene, "print the scene as TOML instead of running it");
  dem->callback([d, &action] { action = [d] { return run_bench_dem(*d); }; });

  auto mo = std::make_shared<ModelOptions>();
  CLI::App* model = bench->add_subcommand(
      "model", "Seed 000's particle models: spring-mass (the NVIDIA particles sample's setup, default 65,536 "
               "particles), sph (a collapsing block of water), vortex (a thick vortex ring), fire (a disc emitter)");
  model->add_option("--kind", mo->bench.kind, "spring-mass | sph | vortex | fire (default spring-mass)")
      ->check(CLI::IsMember({"spring-mass", "sph", "vortex", "fire"}));
  model->add_option("--sum", mo->bench.sum, "vortex: grid-far-field | grid | direct (default grid-far-field)")
      ->check(CLI::IsMember({"grid-far-field", "grid", "direct"}));
  model->add_option("--solver", mo->bench.solver, "sph: wcsph (weakly compressible) | iisph (implicit "
                                                  "incompressible); default wcsph")
      ->check(CLI::IsMember({"wcsph", "iisph"}));
  model->add_option("--dt-factor", mo->bench.dt_factor, "sph: dt as a fraction of the solver's critical step "
                                                        "(default 0.25, at most 0.4)")
      ->check(CLI::Range(1e-6, 0.4));
  model->add_option("--n", mo->bench.n, "number of particles (default 65536)")->check(CLI::PositiveNumber);
  model->add_option("--steps", mo->bench.steps, "timed steps (default 500)")->check(CLI::PositiveNumber);
  model->add_option("--settle", mo->bench.settle_steps, "untimed steps before (default 100)");
  model->add_option("--threads", mo->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  model->add_option("--device", mo->bench.device, "cpu | gpu: spring-mass, weakly compressible SPH and fire steps on the GPU backend (docs/gpu.md; default cpu)")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  model->add_flag("--json", mo->json, "print one JSON object");
  model->callback([mo, &action] { action = [mo] { return run_bench_model(*mo); }; });

  auto rb = std::make_shared<RenderBenchCommand>();
  CLI::App* rend = bench->add_subcommand("render", "Seconds to draw one picture of N random particles");
  rend->add_option("--n", rb->bench.n, "particles (default 100000)")->check(CLI::PositiveNumber);
  rend->add_option("--style", rb->bench.style, "spheres | fire | water (default spheres)")
      ->check(CLI::IsMember({"spheres", "fire", "water"}));
  rend->add_option("--size", rb->size, "WxH (default 1280x720)");
  rend->add_option("--repeat", rb->bench.repeat, "repetitions, median reported (default 3)")->check(CLI::PositiveNumber);
  rend->add_option("--threads", rb->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  rend->add_flag("--json", rb->json, "print one JSON object");
  rend->callback([rb, &action] { action = [rb] { return run_bench_render(*rb); }; });

  auto fb = std::make_shared<FrameBenchCommand>();
  CLI::App* frames = bench->add_subcommand(
      "frames", "Seconds and bytes of one sphere frame, binary and ASCII, against its raw bytes on the same disk");
  frames->add_option("--n", fb->bench.n, "spheres (default 1000000)")->check(CLI::PositiveNumber);
  frames->add_option("--repeat", fb->bench.repeat, "repetitions, interleaved, medians reported (default 3)")
      ->check(CLI::PositiveNumber);
  frames->add_option("--threads", fb->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  frames->add_option("--dir", fb->bench.dir, "folder on the disk to measure (default: the current one)");
  frames->add_flag("--json", fb->json, "print one JSON object");
  frames->callback([fb, &action] { action = [fb] { return run_bench_frames(*fb); }; });

  auto np = std::make_shared<NarrowphaseOptions>();
  CLI::App* narrow = bench->add_subcommand(
      "narrowphase", "Triangle-to-triangle distance on one core: exact, penalty and the hybrids, "
                     "scalar and SIMD, against FCL's triDistance on the same pairs");
  auto& nb = np->bench;
  narrow->add_option("--method", nb.method, "exact | penalty | hybrid-pair | hybrid-batch | all (default all)")
      ->check(CLI::IsMember({"exact", "penalty", "hybrid-pair", "hybrid-batch", "all"}));
  narrow->add_option("--simd", nb.simd, "on | off | both (default both)")->check(CLI::IsMember({"on", "off", "both"}));
  narrow->add_option("--pairs", nb.pairs_file,
                     "read pairs from CSV: p1x,p1y,p1z,p2x,...,q3z a line (two triangles), optional header");
  narrow->add_option("--dump", nb.dump_file, "write dist,px,py,pz,qx,qy,qz a line for the first method run");
  narrow->add_option("--n", nb.n, "generated pairs (default 1000000)")->check(CLI::PositiveNumber);
  narrow->add_option("--kind", nb.kind, "generated pairs: random | near-parallel | touching | intersecting | "
                                        "degenerate | particles (every triangle pair of two 40-triangle "
                                        "granulates near contact; default random)")
      ->check(CLI::IsMember({"random", "near-parallel", "touching", "intersecting", "degenerate", "particles"}));
  narrow->add_option("--scale", nb.scale, "size of the generated triangles (default 1)")->check(CLI::PositiveNumber);
  narrow->add_option("--epsilon", nb.epsilon,
                     "contact margin for the miss rate, times --scale (absolute with --pairs; default 0.01)")
      ->check(CLI::NonNegativeNumber);
  narrow->add_option("--iterations", nb.penalty_iterations, "Newton steps of the penalty method (default 6)")
      ->check(CLI::Range(1, 100));
  narrow->add_option("--batch-threshold", nb.batch_threshold,
                     "hybrid-batch: a batch of 8 with more penalty failures than this is recomputed whole, fewer "
                     "pair by pair (default 0: any failure reruns the batch)")
      ->check(CLI::Range(0, 8));
  narrow->add_option("--repeat", nb.repeat, "timing repetitions, median reported (default 3)")->check(CLI::PositiveNumber);
  narrow->add_option("--seed", nb.seed, "seed of the pair generator (default 1)");
  narrow->add_flag("--json", np->json, "print one JSON object");
  narrow->callback([np, &action] { action = [np] { return run_bench_narrowphase(*np); }; });

  auto me = std::make_shared<MeshOptions>();
  CLI::App* mesh = bench->add_subcommand(
      "mesh", "Mesh-particle DEM: N granulates packed in a hopper (a mesh wall) discharging under gravity");
  mesh->add_option("--n", me->bench.n, "number of granulates (default 1000)")->check(CLI::PositiveNumber);
  mesh->add_option("--points", me->bench.points, "hull points per granulate: 12 gives about 20 triangles, 22 about 40 "
                                                 "(default 12)")->check(CLI::Range(4, 1000));
  mesh->add_option("--steps", me->bench.steps, "timed steps (default 500)")->check(CLI::PositiveNumber);
  mesh->add_option("--settle", me->bench.settle_steps, "untimed steps before (default 5000: 0.1 s)");
  mesh->add_option("--threads", me->bench.threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  mesh->add_option("--method", me->bench.method, "triangle distance: exact | penalty | hybrid-pair | hybrid-batch "
                                                 "(default exact)")
      ->check(CLI::IsMember({"exact", "penalty", "hybrid-pair", "hybrid-batch"}));
  mesh->add_flag("--json", me->json, "print one JSON object");
  mesh->callback([me, &action] { action = [me] { return run_bench_mesh(*me); }; });
}

}  // namespace cascade::app
