#include "render_frames.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "cascade/core/error.hpp"
#include "cascade/io/frame_reader.hpp"
#include "cascade/render/surface.hpp"

namespace cascade::app {

namespace {

render::Style style_of(const Frame& f, const std::string& wanted) {
  if (wanted == "spheres") return render::Style::kSpheres;
  if (wanted == "mesh") return render::Style::kMesh;
  if (wanted == "fire") return render::Style::kFire;
  if (wanted == "water") return render::Style::kWater;
  if (!f.triangles.empty()) return render::Style::kMesh;
  if (f.has("temperature") && (f.has("age") || f.has("strength"))) return render::Style::kFire;
  if (f.has("density")) return render::Style::kWater;
  return render::Style::kSpheres;
}

// The frame's step from its name (particles_NNNNNN.vtp).
std::string step_of(const std::string& file) {
  const auto a = file.find_last_of('_'), b = file.find_last_of('.');
  return a == std::string::npos || b == std::string::npos || b <= a ? file : file.substr(a + 1, b - a - 1);
}

void bounds(const Frame& f, render::Vec3& lo, render::Vec3& hi) {
  for (std::size_t i = 0; i < f.points; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], f.position[3 * i + a]);
      hi[a] = std::max(hi[a], f.position[3 * i + a]);
    }
}

}  // namespace

void parse_size(const std::string& text, RenderOptions& o) {
  int w = 0, h = 0;
  char x = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w < 1 || h < 1 || w > 16384 || h > 16384)
    throw Error("--size must be WxH, for example 1280x720, got '" + text + "'");
  o.width = w, o.height = h;
}

render::Camera parse_camera(const std::string& text) {
  std::vector<double> v;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != 0 || !std::isfinite(d)) throw Error("--camera: '" + item + "' is not a number");
    v.push_back(d);
  }
  if (v.size() != 6 && v.size() != 7) throw Error("--camera must be ex,ey,ez,tx,ty,tz[,fov_degrees]");
  render::Camera c;
  c.eye = {v[0], v[1], v[2]};
  c.target = {v[3], v[4], v[5]};
  if (v.size() == 7) c.fov_degrees = v[6];
  if (!(c.fov_degrees > 1 && c.fov_degrees < 170)) throw Error("--camera: the field of view must lie in 1 .. 170 degrees");
  if (c.eye == c.target) throw Error("--camera: the eye and the target must differ");
  return c;
}

void parse_frames(const std::string& text, RenderOptions& o) {
  if (text == "last") {
    o.first = o.last = -1;
    return;
  }
  const auto colon = text.find(':');
  auto number = [&](const std::string& s, long fallback) {
    if (s.empty()) return fallback;
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (*end != 0) throw Error("--frames must be A:B (frame numbers, either may be empty or negative) or 'last'");
    return v;
  };
  if (colon == std::string::npos) {
    o.first = o.last = number(text, 0);
  } else {
    o.first = number(text.substr(0, colon), 0);
    o.last = number(text.substr(colon + 1), -1);
  }
}

namespace {

// One number per point of the frame for --color: the field itself, a vector's length, or a
// tensor's pressure (−trace / 3).
std::vector<double> field_values(const Frame& f, const std::string& name, const std::string& file) {
  if (!f.has(name)) {
    std::string names;
    for (const auto& [n, v] : f.point_data) names += (names.empty() ? "" : ", ") + n;
    throw Error(file + ": no point field '" + name + "' to colour by (the frame has: " + names + ")" +
                (name == "stress" || name == "coordination" ? "; run the scene with [output] stress = true" : ""));
  }
  const std::vector<double>& v = f.point_data.at(name);
  const std::size_t c = f.points > 0 ? v.size() / f.points : 1;
  std::vector<double> out(f.points);
  for (std::size_t i = 0; i < f.points; ++i) {
    const double* x = v.data() + c * i;
    if (c == 9) out[i] = -(x[0] + x[4] + x[8]) / 3.0;
    else if (c == 1) out[i] = x[0];
    else {
      double s = 0;
      for (std::size_t k = 0; k < c; ++k) s += x[k] * x[k];
      out[i] = std::sqrt(s);
    }
  }
  return out;
}

}  // namespace

RenderSummary render_frames(const std::string& dir, const RenderOptions& o) {
  const auto series = read_pvd(dir + "/particles.pvd");
  const long n = static_cast<long>(series.size());
  const long first = o.first < 0 ? n + o.first : o.first, last = o.last < 0 ? n + o.last : o.last;
  if (first < 0 || last >= n || first > last)
    throw Error(dir + ": frames " + std::to_string(o.first) + ":" + std::to_string(o.last) + " are not in the series of " +
                std::to_string(n) + " frames");
  std::filesystem::create_directories(dir + "/render");
  render::Camera camera;
  if (o.camera) {
    camera = *o.camera;
  } else {
    // One camera for the whole sequence: fitted to the first and the last frame.
    render::Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const long k : {first, last}) {
      const std::string& file = series[std::size_t(k)].second;
      bounds(read_frame_vtp(dir + "/" + file), lo, hi);
      const std::string bodies = dir + "/bodies_" + step_of(file) + ".vtp";  // a world's
      if (std::filesystem::exists(bodies)) bounds(read_frame_vtp(bodies), lo, hi);
    }
    if (!(lo[0] <= hi[0])) lo = {-1, -1, -1}, hi = {1, 1, 1};  // empty frames
    camera = render::fit_camera(lo, hi, double(o.width) / o.height);
  }
  RenderSummary summary;
  // A continuous colour: its range over the first and the last frame (one scale for the film).
  const bool by_field = o.color != "material" && o.color != "id";
  if (by_field) {
    double lo = 1e300, hi = -1e300;
    for (const long k : {first, last}) {
      const std::string file = dir + "/" + series[std::size_t(k)].second;
      for (double v : field_values(read_frame_vtp(file), o.color, file)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    if (!(lo <= hi)) lo = 0, hi = 1;
    summary.color_min = lo, summary.color_max = hi;
  }
  for (long k = first; k <= last; ++k) {
    const Frame f = read_frame_vtp(dir + "/" + series[std::size_t(k)].second);
    const render::Style style = style_of(f, o.style);
    std::vector<double> x(f.points), y(f.points), z(f.points);
    for (std::size_t i = 0; i < f.points; ++i) x[i] = f.position[3 * i], y[i] = f.position[3 * i + 1], z[i] = f.position[3 * i + 2];
    std::vector<render::Vec3> vertices;
    std::vector<double> vorticity_colour, values;  // must outlive d
    render::Drawable d;
    d.x = x, d.y = y, d.z = z;
    if (f.has("radius")) d.radius = f.point_data.at("radius");
    if (style == render::Style::kFire && f.has("temperature")) {
      d.scalar = f.point_data.at("temperature");
      if (f.has("strength") && f.has("vorticity")) {
        // Vortons: colour by vorticity, as a temperature from 500 K (weak) to 2,500 K (strongest).
        const auto& w = f.point_data.at("vorticity");
        double top = 0;
        for (double q : w) top = std::max(top, q);
        for (double q : w) vorticity_colour.push_back(500 + 2000 * (top > 0 ? q / top : 0));
        d.scalar = vorticity_colour;
      }
    } else if (style == render::Style::kSpheres && by_field) {
      values = field_values(f, o.color, dir + "/" + series[std::size_t(k)].second);
      d.value = values;
      d.value_min = summary.color_min, d.value_max = summary.color_max;
    } else if (style == render::Style::kSpheres && f.has(o.color)) {
      d.scalar = f.point_data.at(o.color);
    }
    if (style == render::Style::kMesh) {
      for (std::size_t i = 0; i < f.points; ++i) vertices.push_back({x[i], y[i], z[i]});
      d.vertices = vertices;
      d.triangles = f.triangles;
      if (f.cell_data.count("id")) d.scalar = f.cell_data.at("id");
      if (f.cell_data.count("fixed")) d.triangle_translucent = f.cell_data.at("fixed");  // walls see-through
    }
    // A world's bodies (bodies_NNNNNN.vtp beside the spheres' frame) drawn with the spheres.
    Frame body_frame;
    const std::string body_file = dir + "/bodies_" + step_of(series[std::size_t(k)].second) + ".vtp";
    if (style == render::Style::kSpheres && std::filesystem::exists(body_file)) {
      body_frame = read_frame_vtp(body_file);
      for (std::size_t i = 0; i < body_frame.points; ++i)
        vertices.push_back({body_frame.position[3 * i], body_frame.position[3 * i + 1], body_frame.position[3 * i + 2]});
      d.vertices = vertices;
      d.triangles = body_frame.triangles;
      if (body_frame.cell_data.count("material")) d.triangle_scalar = body_frame.cell_data.at("material");
      if (body_frame.cell_data.count("fixed")) d.triangle_translucent = body_frame.cell_data.at("fixed");
    }
    const auto t0 = std::chrono::steady_clock::now();
    const render::Image img = render::render(d, style, camera, o.width, o.height);
    summary.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary.last_picture = dir + "/render/frame_" + step_of(series[std::size_t(k)].second) + ".png";
    render::write_png(summary.last_picture, img);
    if (o.surface) {
      if (!f.has("radius") || f.point_data.at("radius").empty())
        throw Error(dir + "/" + series[std::size_t(k)].second + ": --surface needs the particles' radius in the frame");
      const double spacing = 2 * f.point_data.at("radius")[0];
      render::write_obj(dir + "/render/surface_" + step_of(series[std::size_t(k)].second) + ".obj",
                        render::particle_surface(x, y, z, spacing));
    }
    ++summary.frames;
    summary.points = f.points;
  }
  if (!o.video.empty()) {
    if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
      throw Error("--video needs ffmpeg (Debian package ffmpeg); the PNG frames are in " + dir + "/render");
    const std::string cmd = "ffmpeg -y -loglevel error -framerate 25 -pattern_type glob -i '" + dir +
                            "/render/frame_*.png' -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' '" + o.video + "'";
    if (std::system(cmd.c_str()) != 0) throw Error("ffmpeg failed to make " + o.video);
  }
  return summary;
}

}  // namespace cascade::app
