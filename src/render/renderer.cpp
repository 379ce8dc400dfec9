#include "cascade/render/renderer.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"

namespace cascade::render {

namespace {

Vec3 normalized(Vec3 a) {
  const double l = std::sqrt(dot(a, a));
  return l > 0 ? Vec3{a[0] / l, a[1] / l, a[2] / l} : Vec3{0, 0, 1};
}

// The camera as a view basis and a focal length in pixels.
struct View {
  Vec3 eye, right, up, forward;
  double focal, cx, cy;
  View(const Camera& c, int w, int h) : eye(c.eye) {
    forward = normalized({c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]});
    right = normalized(cross(forward, c.up));
    up = cross(right, forward);
    focal = 0.5 * h / std::tan(0.5 * c.fov_degrees * std::numbers::pi / 180.0);
    cx = 0.5 * w, cy = 0.5 * h;
  }
  // View coordinates (x right, y up, z depth) of a world point.
  [[nodiscard]] Vec3 to_view(double x, double y, double z) const {
    const Vec3 d{x - eye[0], y - eye[1], z - eye[2]};
    return {dot(d, right), dot(d, up), dot(d, forward)};
  }
};

constexpr double kNear = 1e-6;

// Rows [b, e) of the picture belong to one worker; every primitive is clipped to them.
template <class F>
void by_rows(int height, F&& f) {
  parallel_for(static_cast<std::size_t>(height), [&](std::size_t b, std::size_t e, int) { f(int(b), int(e)); }, 8);
}

// A projected sphere: screen centre, screen radius, view depth of the centre, world radius.
struct Disc {
  double sx, sy, rs, z, r;
};
bool project(const View& v, double x, double y, double z, double r, Disc& out) {
  const Vec3 p = v.to_view(x, y, z);
  if (p[2] <= kNear + r) return false;
  out = {v.cx + p[0] / p[2] * v.focal, v.cy - p[1] / p[2] * v.focal, std::max(0.5, r / p[2] * v.focal), p[2], r};
  return true;
}

// Calls f(px, py, u, v) for the pixels of rows [r0, r1) inside the disc, (u, v) the offset in
// units of the screen radius (v up).
template <class F>
void cover(const Disc& d, int width, int r0, int r1, F&& f) {
  const int y0 = std::max(r0, int(std::floor(d.sy - d.rs))), y1 = std::min(r1 - 1, int(std::ceil(d.sy + d.rs)));
  const int x0 = std::max(0, int(std::floor(d.sx - d.rs))), x1 = std::min(width - 1, int(std::ceil(d.sx + d.rs)));
  for (int py = y0; py <= y1; ++py)
    for (int px = x0; px <= x1; ++px) {
      const double u = (px + 0.5 - d.sx) / d.rs, v = -(py + 0.5 - d.sy) / d.rs;
      if (u * u + v * v <= 1.0) f(px, py, u, v);
    }
}

std::array<double, 3> palette(double s) {
  static const double colours[8][3] = {{0.80, 0.36, 0.20}, {0.20, 0.45, 0.80}, {0.30, 0.70, 0.35}, {0.85, 0.75, 0.25},
                                       {0.60, 0.35, 0.75}, {0.25, 0.70, 0.75}, {0.85, 0.45, 0.60}, {0.55, 0.55, 0.55}};
  const auto k = static_cast<std::size_t>(std::fmod(std::abs(std::floor(s)), 8.0));
  return {colours[k][0], colours[k][1], colours[k][2]};
}

}  // namespace

std::array<double, 3> colour_map(double t) {
  // A perceptually even ramp (close to viridis): five stops, linear between them.
  static const double stops[5][3] = {{0.267, 0.005, 0.329}, {0.229, 0.322, 0.546}, {0.128, 0.567, 0.551},
                                     {0.369, 0.789, 0.383}, {0.993, 0.906, 0.144}};
  if (!(t >= 0)) t = 0;  // (NaN too)
  if (t > 1) t = 1;
  const double x = 4 * t;
  const int k = std::min(3, int(x));
  const double f = x - k;
  return {stops[k][0] + f * (stops[k + 1][0] - stops[k][0]), stops[k][1] + f * (stops[k + 1][1] - stops[k][1]),
          stops[k][2] + f * (stops[k + 1][2] - stops[k][2])};
}

namespace {

// Sky: a vertical gradient, lighter towards the top.
std::array<double, 3> sky(double t) {  // t in [-1, 1]: view direction's vertical component
  const double a = 0.5 * (t + 1.0);
  return {0.55 + 0.25 * a, 0.62 + 0.25 * a, 0.70 + 0.25 * a};
}

Image blank(int w, int h) {
  Image img;
  img.width = w, img.height = h;
  img.rgb.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0.0f);
  return img;
}

void background(Image& img) {
  for (int y = 0; y < img.height; ++y) {
    const auto c = sky(0.9 - 1.4 * y / std::max(1, img.height - 1));
    for (int x = 0; x < img.width; ++x)
      for (int k = 0; k < 3; ++k) img.rgb[3 * (std::size_t(y) * img.width + x) + k] = float(c[k]);
  }
}

double radius_of(const Drawable& d, std::size_t i) { return d.radius.empty() ? d.uniform_radius : d.radius[i]; }

// Light from the upper left, behind the camera (view space, pointing towards the light).
const Vec3 kLight = normalized({-0.4, 0.6, -0.7});

// The spheres into img where they are nearer than `depth` (view-space depth per pixel).
void draw_spheres(const Drawable& d, const View& v, Image& img, std::vector<double>& depth) {
  const int w = img.width, h = img.height;
  const Vec3 half = normalized({kLight[0], kLight[1], kLight[2] - 1.0});
  by_rows(h, [&](int r0, int r1) {
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      Disc disc;
      if (!project(v, d.x[i], d.y[i], d.z[i], radius_of(d, i), disc)) continue;
      if (disc.sy + disc.rs < r0 || disc.sy - disc.rs > r1) continue;
      const auto base = !d.value.empty()
                            ? colour_map((d.value[i] - d.value_min) / (d.value_max > d.value_min ? d.value_max - d.value_min : 1.0))
                            : palette(d.scalar.empty() ? 0.0 : d.scalar[i]);
      cover(disc, w, r0, r1, [&](int px, int py, double u, double q) {
        const double nz = std::sqrt(std::max(0.0, 1.0 - u * u - q * q));
        const double z = disc.z - disc.r * nz;
        const std::size_t k = std::size_t(py) * w + px;
        if (!(z < depth[k])) return;
        depth[k] = z;
        const Vec3 n{u, q, -nz};
        const double lambert = std::max(0.0, dot(n, kLight)), spec = std::pow(std::max(0.0, dot(n, half)), 40.0);
        for (int c = 0; c < 3; ++c) img.rgb[3 * k + c] = float(base[c] * (0.18 + 0.82 * lambert) + 0.35 * spec);
      });
    }
  });
}

// The triangles into img where they are nearer than `depth`; `scalar` colours them per triangle.
void draw_meshes(const Drawable& d, std::span<const double> scalar, const View& v, Image& img, std::vector<double>& depth,
                 bool translucent_pass = false) {
  const int w = img.width, h = img.height;
  const Vec3 light_world = normalized({v.right[0] * kLight[0] + v.up[0] * kLight[1] + v.forward[0] * kLight[2],
                                       v.right[1] * kLight[0] + v.up[1] * kLight[1] + v.forward[1] * kLight[2],
                                       v.right[2] * kLight[0] + v.up[2] * kLight[1] + v.forward[2] * kLight[2]});
  by_rows(h, [&](int r0, int r1) {
    for (std::size_t t = 0; t < d.triangles.size(); ++t) {
      const bool see_through = !d.triangle_translucent.empty() && d.triangle_translucent[t] != 0;
      if (see_through != translucent_pass) continue;  // opaque ones first, then the see-through over them
      const auto& tri = d.triangles[t];
      double sx[3], sy[3], sz[3];
      bool visible = true;
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = d.vertices[tri[k]];
        const Vec3 q = v.to_view(p[0], p[1], p[2]);
        visible = visible && q[2] > kNear;
        sx[k] = v.cx + q[0] / q[2] * v.focal, sy[k] = v.cy - q[1] / q[2] * v.focal, sz[k] = q[2];
      }
      if (!visible) continue;
      const Vec3& a = d.vertices[tri[0]];
      const Vec3& b = d.vertices[tri[1]];
      const Vec3& c = d.vertices[tri[2]];
      const Vec3 n = normalized(cross({b[0] - a[0], b[1] - a[1], b[2] - a[2]}, {c[0] - a[0], c[1] - a[1], c[2] - a[2]}));
      const double shade = 0.2 + 0.8 * std::abs(dot(n, light_world));  // two-sided
      const auto base = palette(scalar.empty() ? 0.0 : scalar[t]);
      const double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
      if (std::abs(area) < 1e-12) continue;
      const int y0 = std::max(r0, int(std::floor(std::min({sy[0], sy[1], sy[2]}))));
      const int y1 = std::min(r1 - 1, int(std::ceil(std::max({sy[0], sy[1], sy[2]}))));
      const int x0 = std::max(0, int(std::floor(std::min({sx[0], sx[1], sx[2]}))));
      const int x1 = std::min(w - 1, int(std::ceil(std::max({sx[0], sx[1], sx[2]}))));
      for (int py = y0; py <= y1; ++py)
        for (int px = x0; px <= x1; ++px) {
          const double X = px + 0.5, Y = py + 0.5;
          const double w0 = ((sx[1] - X) * (sy[2] - Y) - (sx[2] - X) * (sy[1] - Y)) / area;
          const double w1 = ((sx[2] - X) * (sy[0] - Y) - (sx[0] - X) * (sy[2] - Y)) / area;
          const double w2 = 1.0 - w0 - w1;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const double z = w0 * sz[0] + w1 * sz[1] + w2 * sz[2];
          const std::size_t k = std::size_t(py) * w + px;
          if (!(z < depth[k])) continue;
          if (see_through) {  // blended over what is behind, which stays visible (no depth written)
            constexpr float kOpacity = 0.35f;
            for (int ch = 0; ch < 3; ++ch)
              img.rgb[3 * k + ch] = kOpacity * float(base[ch] * shade) + (1 - kOpacity) * img.rgb[3 * k + ch];
            continue;
          }
          depth[k] = z;
          for (int ch = 0; ch < 3; ++ch) img.rgb[3 * k + ch] = float(base[ch] * shade);
        }
    }
  });
}

// The colour map as a bar along the right edge, low values at the bottom, with a dark frame.
void colour_bar(Image& img) {
  const int h = img.height, w = img.width;
  const int x0 = w - std::max(12, w / 40) - std::max(8, w / 80), x1 = w - std::max(8, w / 80);
  const int y0 = h / 8, y1 = h - h / 8;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const bool frame = y == y0 || y == y1 || x == x0 || x == x1;
      const auto c = colour_map(double(y1 - y) / std::max(1, y1 - y0));
      for (int k = 0; k < 3; ++k) img.rgb[3 * (std::size_t(y) * w + x) + k] = frame ? 0.05f : float(c[k]);
    }
}

// Spheres, and the triangles of any meshes among them (a world of spheres and bodies), in one
// depth buffer.
Image spheres(const Drawable& d, const View& v, int w, int h) {
  Image img = blank(w, h);
  background(img);
  std::vector<double> depth(static_cast<std::size_t>(w) * h, std::numeric_limits<double>::infinity());
  draw_spheres(d, v, img, depth);
  if (!d.triangles.empty()) {
    draw_meshes(d, d.triangle_scalar, v, img, depth);
    draw_meshes(d, d.triangle_scalar, v, img, depth, true);
  }
  if (!d.value.empty()) colour_bar(img);
  return img;
}

Image meshes(const Drawable& d, const View& v, int w, int h) {
  Image img = blank(w, h);
  background(img);
  std::vector<double> depth(static_cast<std::size_t>(w) * h, std::numeric_limits<double>::infinity());
  draw_meshes(d, d.scalar, v, img, depth);
  draw_meshes(d, d.scalar, v, img, depth, true);
  return img;
}

Image fire(const Drawable& d, const View& v, int w, int h) {
  Image img = blank(w, h);
  by_rows(h, [&](int r0, int r1) {
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      Disc disc;
      if (!project(v, d.x[i], d.y[i], d.z[i], radius_of(d, i), disc)) continue;
      if (disc.sy + disc.rs < r0 || disc.sy - disc.rs > r1) continue;
      const double t = d.scalar.empty() ? 1500.0 : d.scalar[i];
      // Emission grows steeply with temperature (the visible part of Stefan–Boltzmann);
      // small splats carry the same energy as large ones.
      const double hot = std::clamp((t - 500.0) / 1000.0, 0.0, 2.0);
      const double energy = hot * hot * hot / std::max(1.0, disc.rs * disc.rs);
      if (energy <= 0) continue;
      const auto colour = blackbody(t);
      cover(disc, w, r0, r1, [&](int px, int py, double u, double q) {
        const double g = energy * std::exp(-3.0 * (u * u + q * q));
        const std::size_t k = 3 * (std::size_t(py) * w + px);
        for (int c = 0; c < 3; ++c) img.rgb[k + c] += float(g * colour[c]);
      });
    }
  });
  // Exposure from the picture itself (99th percentile of the lit pixels), then a soft
  // saturation, so that any number of particles gives a picture that is neither black nor white.
  std::vector<float> lum;
  for (std::size_t k = 0; k < img.rgb.size(); k += 3)
    if (img.rgb[k] + img.rgb[k + 1] + img.rgb[k + 2] > 0) lum.push_back(img.rgb[k] + img.rgb[k + 1] + img.rgb[k + 2]);
  if (lum.empty()) return img;
  const std::size_t at = lum.size() * 99 / 100;
  std::nth_element(lum.begin(), lum.begin() + static_cast<std::ptrdiff_t>(at), lum.end());
  const double exposure = 2.0 / std::max(1e-30f, lum[at]);
  for (float& c : img.rgb) c = float(1.0 - std::exp(-exposure * c));
  return img;
}

Image water(const Drawable& d, const View& v, int w, int h) {
  // Splats 1.5 times the particle radius overlap into one surface before the smoothing.
  constexpr double kSplat = 1.5;
  Image img = blank(w, h);
  background(img);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> depth(n, inf), thick(n, 0.0), smooth(n, inf), tmp(n, inf);
  double typical = 0;  // median screen radius: the smoothing width
  std::vector<double> radii;
  by_rows(h, [&](int r0, int r1) {
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      Disc disc;
      if (!project(v, d.x[i], d.y[i], d.z[i], kSplat * radius_of(d, i), disc)) continue;
      if (disc.sy + disc.rs < r0 || disc.sy - disc.rs > r1) continue;
      cover(disc, w, r0, r1, [&](int px, int py, double u, double q) {
        const double nz = std::sqrt(std::max(0.0, 1.0 - u * u - q * q));
        const std::size_t k = std::size_t(py) * w + px;
        depth[k] = std::min(depth[k], disc.z - disc.r * nz);
        thick[k] += 2.0 * disc.r * nz;
      });
    }
  });
  for (std::size_t i = 0; i < d.x.size(); i += std::max<std::size_t>(1, d.x.size() / 1000)) {
    Disc disc;
    if (project(v, d.x[i], d.y[i], d.z[i], kSplat * radius_of(d, i), disc)) radii.push_back(disc.rs);
  }
  if (!radii.empty()) {
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
    typical = radii[radii.size() / 2];
  }
  // Bilateral smoothing of the depth, separable: kernel width ~ 3 splat radii on screen, depth
  // range ~ 3 splat radii in the world (edges between sheets of water stay sharp).
  const int k = std::clamp(int(std::lround(3.0 * typical)), 1, 24);
  const double sigma_s = std::max(1.0, 0.5 * k), range = 3.0 * kSplat * (d.radius.empty() ? d.uniform_radius : d.radius[0]);
  auto pass = [&](const std::vector<double>& in, std::vector<double>& out, int dx, int dy) {
    by_rows(h, [&](int r0, int r1) {
      for (int y = r0; y < r1; ++y)
        for (int x = 0; x < w; ++x) {
          const std::size_t c = std::size_t(y) * w + x;
          if (!std::isfinite(in[c])) {
            out[c] = in[c];
            continue;
          }
          double sw = 0, sz = 0;
          for (int t = -k; t <= k; ++t) {
            const int xx = x + t * dx, yy = y + t * dy;
            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            const double z = in[std::size_t(yy) * w + xx];
            if (!std::isfinite(z)) continue;
            const double dz = (z - in[c]) / range;
            const double wt = std::exp(-0.5 * t * t / (sigma_s * sigma_s) - 0.5 * dz * dz);
            sw += wt, sz += wt * z;
          }
          out[c] = sz / sw;
        }
    });
  };
  pass(depth, tmp, 1, 0);
  pass(tmp, smooth, 0, 1);
  // Shading: normals from the smoothed depth (the smaller of the one-sided differences, so
  // that silhouettes do not smear), Fresnel reflection of the sky, refraction of the
  // background through the water's thickness (Beer–Lambert), a specular highlight.
  const Vec3 half = normalized({kLight[0], kLight[1], kLight[2] - 1.0});
  const double absorb[3] = {6.0 / (10 * range), 2.0 / (10 * range), 1.0 / (10 * range)};
  auto position = [&](int x, int y, double z) {
    return Vec3{(x + 0.5 - v.cx) / v.focal * z, -(y + 0.5 - v.cy) / v.focal * z, z};
  };
  by_rows(h, [&](int r0, int r1) {
    for (int y = r0; y < r1; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t c = std::size_t(y) * w + x;
        const double z = smooth[c];
        if (!std::isfinite(z)) continue;
        const Vec3 p = position(x, y, z);
        auto diff = [&](int dx, int dy) -> Vec3 {
          Vec3 best{0, 0, 0};
          double len = inf;
          for (int s : {1, -1}) {
            const int xx = x + s * dx, yy = y + s * dy;
            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            const double zz = smooth[std::size_t(yy) * w + xx];
            if (!std::isfinite(zz)) continue;
            const Vec3 q = position(xx, yy, zz);
            const Vec3 dd{s * (q[0] - p[0]), s * (q[1] - p[1]), s * (q[2] - p[2])};
            if (std::abs(dd[2]) < len) len = std::abs(dd[2]), best = dd;
          }
          return best;
        };
        Vec3 nrm = normalized(cross(diff(0, 1), diff(1, 0)));
        if (nrm[2] > 0) nrm = {-nrm[0], -nrm[1], -nrm[2]};  // towards the camera
        const Vec3 view = normalized({-p[0], -p[1], -p[2]});
        const double cosv = std::clamp(dot(nrm, view), 0.0, 1.0);
        const double fresnel = 0.02 + 0.98 * std::pow(1.0 - cosv, 5.0);
        const Vec3 refl{2 * cosv * nrm[0] - view[0], 2 * cosv * nrm[1] - view[1], 2 * cosv * nrm[2] - view[2]};
        const auto s = sky(std::clamp(refl[1], -1.0, 1.0));
        const double spec = std::pow(std::max(0.0, dot(nrm, half)), 60.0);
        for (int ch = 0; ch < 3; ++ch) {
          const double behind = img.rgb[3 * c + ch] * std::exp(-absorb[ch] * thick[c]) + 0.02 * (ch == 2);
          img.rgb[3 * c + ch] = float((1 - fresnel) * behind + fresnel * s[ch] + 0.6 * spec);
        }
      }
  });
  return img;
}

}  // namespace

Camera fit_camera(const Vec3& lo, const Vec3& hi, double aspect) {
  Camera c;
  const Vec3 centre{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  const double radius = 0.5 * std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                        (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const double half = 0.5 * c.fov_degrees * std::numbers::pi / 180.0;
  const double fit = std::min(half, std::atan(std::tan(half) * aspect));
  const double distance = std::max(radius, 1e-9) / std::sin(fit) * 1.05;
  const Vec3 dir = normalized({0.45, -1.0, 0.45});
  c.target = centre;
  c.eye = {centre[0] - dir[0] * distance, centre[1] - dir[1] * distance, centre[2] + dir[2] * distance};
  return c;
}

Image render(const Drawable& d, Style style, const Camera& camera, int width, int height) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384) throw Error("render: the size must lie in 1 .. 16384");
  const View v(camera, width, height);
  switch (style) {
    case Style::kSpheres: return spheres(d, v, width, height);
    case Style::kMesh: return meshes(d, v, width, height);
    case Style::kFire: return fire(d, v, width, height);
    case Style::kWater: return water(d, v, width, height);
  }
  return spheres(d, v, width, height);
}

std::array<double, 3> blackbody(double t) {
  // Planck's law at three wavelengths (red 610, green 550, blue 465 nm), normalised.
  auto planck = [t](double nm) {
    const double l = nm * 1e-9;
    return 1.0 / (std::pow(l, 5.0) * (std::exp(1.438777e-2 / (l * std::max(t, 1.0))) - 1.0));
  };
  const double r = planck(610), g = planck(550), b = planck(465), m = std::max({r, g, b});
  return {r / m, g / m, b / m};
}

void write_png(const std::string& path, const Image& img) {
  const std::size_t w = static_cast<std::size_t>(img.width), h = static_cast<std::size_t>(img.height);
  std::vector<unsigned char> raw((3 * w + 1) * h);
  for (std::size_t y = 0; y < h; ++y) {
    raw[y * (3 * w + 1)] = 0;  // no filter
    for (std::size_t x = 0; x < 3 * w; ++x) {
      const double c = std::clamp(double(img.rgb[y * 3 * w + x]), 0.0, 1.0);
      const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;  // sRGB
      raw[y * (3 * w + 1) + 1 + x] = static_cast<unsigned char>(std::lround(255.0 * s));
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<unsigned char> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw Error(path + ": compression failed");
  AtomicFile file(path, true);
  std::FILE* f = file.get();
  auto chunk = [&](const char* type, const unsigned char* data, std::size_t size) {
    const unsigned char len[4] = {static_cast<unsigned char>(size >> 24), static_cast<unsigned char>(size >> 16),
                                  static_cast<unsigned char>(size >> 8), static_cast<unsigned char>(size)};
    std::fwrite(len, 1, 4, f);
    std::fwrite(type, 1, 4, f);
    if (size > 0) std::fwrite(data, 1, size, f);
    uLong crc = crc32(0, reinterpret_cast<const Bytef*>(type), 4);
    if (size > 0) crc = crc32(crc, data, static_cast<uInt>(size));
    const unsigned char c[4] = {static_cast<unsigned char>(crc >> 24), static_cast<unsigned char>(crc >> 16),
                                static_cast<unsigned char>(crc >> 8), static_cast<unsigned char>(crc)};
    std::fwrite(c, 1, 4, f);
  };
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::fwrite(signature, 1, 8, f);
  const unsigned char ihdr[13] = {static_cast<unsigned char>(w >> 24), static_cast<unsigned char>(w >> 16),
                                  static_cast<unsigned char>(w >> 8),  static_cast<unsigned char>(w),
                                  static_cast<unsigned char>(h >> 24), static_cast<unsigned char>(h >> 16),
                                  static_cast<unsigned char>(h >> 8),  static_cast<unsigned char>(h),
                                  8, 2, 0, 0, 0};  // 8-bit RGB
  chunk("IHDR", ihdr, 13);
  chunk("IDAT", packed.data(), packed_size);
  chunk("IEND", nullptr, 0);
  file.commit();
}

}  // namespace cascade::render
