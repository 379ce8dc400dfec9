#pragma once
// Turning a run's frames into pictures: shared by `cascade render` and a scene's [render].

#include <optional>
#include <string>

#include "cascade/render/renderer.hpp"

namespace cascade::app {

struct RenderOptions {
  int width = 1280, height = 720;
  std::optional<render::Camera> camera;  ///< absent: fitted to the first and last frames
  long first = 0, last = -1;             ///< frames of particles.pvd, inclusive; negative: from the end
  std::string style = "auto";            ///< auto | spheres | mesh | fire | water
  std::string video;                     ///< an .mp4 to make with ffmpeg, if not empty
  bool surface = false;                  ///< also the water's surface, render/surface_NNNNNN.obj
  /// Spheres coloured by: "material" (default), "id", or a field of the frames — "velocity",
  /// "stress" (the pressure −trace/3), "coordination" or any point-data name (a vector by its
  /// length) — through a colour map with a bar, over the range of the first and last frames.
  std::string color = "material";
};

/// Renders DIR/particles.pvd's frames into DIR/render/frame_NNNNNN.png (NNNNNN as in the frame's
/// name); returns the number of pictures and the seconds spent drawing them (files excluded).
struct RenderSummary {
  std::size_t frames = 0;
  double seconds = 0;
  std::size_t points = 0;  ///< of the last frame
  std::string last_picture;
  double color_min = 0, color_max = 0;  ///< the field's range (a continuous --color)
};
RenderSummary render_frames(const std::string& dir, const RenderOptions& options);

/// Parses "W x H" ("1280x720"), "ex,ey,ez,tx,ty,tz[,fov]" and "A:B" (either side may be empty).
void parse_size(const std::string& text, RenderOptions& o);
render::Camera parse_camera(const std::string& text);
void parse_frames(const std::string& text, RenderOptions& o);

}  // namespace cascade::app
