// `cascade run [SCENE.toml] [--out DIR] [--threads N] [--steps N] [--resume CHECKPOINT] [--device cpu|gpu]`
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/halo.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"
#include "cascade/run/simulation.hpp"
#include "commands.hpp"
#include "default_scene.hpp"
#include "render_frames.hpp"

namespace cascade::app {

namespace {

struct CommandOptions {
  std::string scene;
  std::string device;  // empty: the scene's
  int threads = 0;
  RunOptions run;
};

// A scene's [render]: pictures of its frames once the run is over.
void render_after_run(const Scene& scene) {
  if (!scene.render.enabled) return;
  RenderOptions r;
  r.width = scene.render.width, r.height = scene.render.height;
  r.first = scene.render.all_frames ? 0 : -1;
  r.last = -1;
  r.style = scene.render.style;
  r.color = scene.render.color;
  if (scene.render.camera) {
    const auto& c = *scene.render.camera;
    render::Camera cam;
    cam.eye = {c[0], c[1], c[2]};
    cam.target = {c[3], c[4], c[5]};
    cam.fov_degrees = scene.render.fov_degrees;
    r.camera = cam;
  }
  const RenderSummary s = render_frames(scene.output.dir, r);
  std::printf("render: %zu picture(s), %.3f s per frame; last: %s\n", s.frames, s.frames ? s.seconds / double(s.frames) : 0.0,
              s.last_picture.c_str());
}

int run(const CommandOptions& o) {
  if (o.threads > 0) set_thread_count(o.threads);
  if (process_rank() != 0) std::freopen("/dev/null", "w", stdout);  // one summary, from the first process
  // With several processes each builds only the spheres of its sub-domain (docs/parallel.md).
  std::unique_ptr<Halo> halo;
  ShareOf share;
  if (process_count() > 1)
    share = [&halo](const Scene& s) -> std::optional<SceneShare> {
      if (s.model.kind != ModelKind::kDem) return std::nullopt;
      try {
        halo = make_halo(s.settings, s.parallel);
      } catch (const Error& e) {
        throw Error(s.source + ": " + e.what());
      }
      Halo* h = halo.get();
      return SceneShare{[h](Vec3 x) { return h->owns(x[0], x[1], x[2]); }, halo->owned_box(),
                        [h](std::span<const double> rows, std::size_t fields, double width) {
                          return h->share_near(rows, fields, width);
                        }};
    };
  // Without a scene file: resuming, the scene recorded beside the checkpoint; else the default.
  std::optional<SceneRecord> recorded;
  if (o.scene.empty() && !o.run.resume.empty())
    recorded = read_scene_record(std::filesystem::path(o.run.resume).parent_path().string());
  Scene scene = !o.scene.empty() ? load_scene(o.scene, share)
                : recorded      ? parse_scene(recorded->text, recorded->path, recorded->base_dir, share)
                                : parse_scene(kDefaultScene, "built-in default scene", ".", share);
  // A recorded scene goes on in its own folder (the checkpoint's), unless --out says otherwise.
  RunOptions options = o.run;
  if (!o.device.empty()) options.device = parse_device(o.device);
  if (recorded && options.out.empty()) options.out = std::filesystem::path(o.run.resume).parent_path().string();
  // Every kind of scene runs the same way (src/run: one entry per kind).
  const std::unique_ptr<Simulation> sim = make_simulation(std::move(scene), options, std::move(halo));
  const RunResult r = sim->run_to(sim->scene().steps);
  sim->finish(r);
  if (r.status == 0 && process_rank() == 0) render_after_run(sim->scene());
  return r.status;
}

}  // namespace

void add_run_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<CommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run a scene (TOML, see docs/scene-format.md): DEM, SPH or spring-mass; without a scene, the built-in default: "
             "4,000 beads poured into a box");
  cmd->add_option("scene", o->scene, "scene file");
  cmd->add_option("--out", o->run.out, "output directory (default: the scene's [output] dir)");
  cmd->add_option("--threads", o->threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  cmd->add_option("--steps", o->run.steps, "total number of steps, overriding the scene");
  cmd->add_option("--resume", o->run.resume,
                  "continue from a checkpoint written by a run of the same scene (without SCENE: the scene recorded "
                  "beside the checkpoint, cascade_scene.toml, going on in the checkpoint's folder)");
  cmd->add_option("--device", o->device, "where to step: cpu or gpu, overriding the scene's [simulation] device (docs/gpu.md)")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  cmd->callback([o, &action] { action = [o] { return run(*o); }; });
}

}  // namespace cascade::app

