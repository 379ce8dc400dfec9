// `cascade render OUTDIR [--size WxH] [--camera ...] [--frames A:B] [--video FILE.mp4] [--style S]`
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "render_frames.hpp"

namespace cascade::app {

namespace {
struct RenderCommandOptions {
  std::string dir, size = "1280x720", camera, frames = ":", video, style = "auto", color = "material";
  bool surface = false;
};

int run_render(const RenderCommandOptions& c) {
  RenderOptions o;
  parse_size(c.size, o);
  if (!c.camera.empty()) o.camera = parse_camera(c.camera);
  parse_frames(c.frames, o);
  o.style = c.style;
  o.color = c.color;
  o.video = c.video;
  o.surface = c.surface;
  const RenderSummary s = render_frames(c.dir, o);
  std::printf("%zu picture(s) in %s/render, %dx%d, %.3f s per frame to draw (%zu points in the last); last: %s\n",
              s.frames, c.dir.c_str(), o.width, o.height, s.frames ? s.seconds / double(s.frames) : 0.0, s.points,
              s.last_picture.c_str());
  if (o.color != "material" && o.color != "id")
    std::printf("colour: %s from %.6g (dark blue, bottom of the bar) to %.6g (yellow, top)\n", o.color.c_str(), s.color_min,
                s.color_max);
  if (!o.video.empty()) std::printf("video: %s\n", o.video.c_str());
  return 0;
}
}  // namespace

void add_render_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Turn a run's output into PNG pictures (headless, CPU): shaded spheres and meshes for DEM, "
                "screen-space fluid for SPH water, blackbody splats for fire and vortons");
  cmd->add_option("outdir", o->dir, "the run's output directory (with particles.pvd)")->required();
  cmd->add_option("--size", o->size, "picture size WxH (default 1280x720)");
  cmd->add_option("--camera", o->camera, "ex,ey,ez,tx,ty,tz[,fov_degrees]: eye, target, vertical field of view "
                                         "(default: fitted to the first and last frames)");
  cmd->add_option("--frames", o->frames, "A:B frames of particles.pvd, inclusive, negative from the end; 'last' "
                                         "(default: all)");
  cmd->add_option("--video", o->video, "also make this .mp4 from the pictures (needs ffmpeg)");
  cmd->add_flag("--surface", o->surface, "also write the water's surface (marching tetrahedra over the kernel-summed "
                                        "density) as render/surface_NNNNNN.obj");
  cmd->add_option("--color", o->color, "spheres coloured by: material (default) | id | velocity | stress (pressure) | "
                                       "coordination | any point field of the frames; a colour map with a bar");
  cmd->add_option("--style", o->style, "auto | spheres | mesh | fire | water (default auto: from the frame's fields)")
      ->check(CLI::IsMember({"auto", "spheres", "mesh", "fire", "water"}));
  cmd->callback([o, &action] { action = [o] { return run_render(*o); }; });
}

}  // namespace cascade::app
