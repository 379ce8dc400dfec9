#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "cascade/core/parallel.hpp"
#include "cascade/render/renderer.hpp"

namespace cascade::render {
namespace {

Camera looking_down_y(double distance) {
  Camera c;
  c.eye = {0, -distance, 0};
  c.target = {0, 0, 0};
  c.fov_degrees = 40;
  return c;
}

TEST(Renderer, ASphereCoversTheCentreAndTheNearerOneWins) {
  const double x[] = {0, 0.3}, y[] = {0, -1.0}, z[] = {0, 0}, r[] = {0.5, 0.2}, material[] = {0, 1};
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.radius = r, d.scalar = material;
  const Image img = render(d, Style::kSpheres, looking_down_y(5), 200, 100);
  const Image only_first = [&] {
    Drawable one = d;
    one.x = std::span<const double>(x, 1), one.y = std::span<const double>(y, 1), one.z = std::span<const double>(z, 1);
    one.radius = std::span<const double>(r, 1), one.scalar = std::span<const double>(material, 1);
    return render(one, Style::kSpheres, looking_down_y(5), 200, 100);
  }();
  const Image empty = render(Drawable{}, Style::kSpheres, looking_down_y(5), 200, 100);
  // Background in the corner; the sphere (material 0: orange-red) at the centre.
  EXPECT_EQ(img.at(0, 0), empty.at(0, 0));
  const auto c = only_first.at(100, 50);
  EXPECT_GT(c[0], c[2]);
  EXPECT_NE(c, empty.at(100, 50));
  // The small sphere in front (material 1: blue) hides the big one where they overlap: its
  // centre is at x = 0.3, 4 m from the eye, i.e. (0.3/4) * focal pixels right of the centre.
  const double focal = 50 / std::tan(20 * 3.14159265358979 / 180);
  const int px = 100 + int(0.3 / 4.0 * focal);
  const auto front = img.at(px, 50);
  EXPECT_GT(front[2], front[0]);
  EXPECT_EQ(img.at(100 - int(0.3 / 5 * focal), 50), only_first.at(100 - int(0.3 / 5 * focal), 50));
}

// Spheres with mesh bodies (a world): one depth buffer, so a sphere in front of a square hides
// it, the square hides a sphere behind it, and the square shows where no sphere is.
TEST(Renderer, SpheresAndMeshesShareOneDepthBuffer) {
  const double x[] = {0, 0.6}, y[] = {-1.0, 1.0}, z[] = {0, 0}, r[] = {0.2, 0.2}, material[] = {1, 1};
  const Vec3 v[] = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};  // a square in the plane y = 0
  const std::array<std::uint32_t, 3> t[] = {{0, 1, 2}, {0, 2, 3}};
  const double square_material[] = {0, 0};
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.radius = r, d.scalar = material;
  d.vertices = v, d.triangles = t, d.triangle_scalar = square_material;
  const Image img = render(d, Style::kSpheres, looking_down_y(5), 200, 100);
  const Image empty = render(Drawable{}, Style::kSpheres, looking_down_y(5), 200, 100);
  const double focal = 50 / std::tan(20 * 3.14159265358979 / 180);
  const auto front = img.at(100, 50);  // the sphere at y = -1, in front of the square
  EXPECT_GT(front[2], front[0]) << "blue sphere (material 1)";
  const auto square = img.at(100 - int(0.6 / 5 * focal), 50);  // the square alone
  EXPECT_NE(square, empty.at(100 - int(0.6 / 5 * focal), 50));
  EXPECT_GT(square[0], square[2]) << "orange square (material 0)";
  const auto behind = img.at(100 + int(0.6 / 6 * focal), 50);  // the sphere at y = +1 is hidden
  EXPECT_GT(behind[0], behind[2]) << "the square, not the sphere behind it";
  EXPECT_EQ(img.at(0, 0), empty.at(0, 0));
}

// A see-through wall (a fixed body) shows the sphere behind it, tinted; the colour map runs
// from dark blue to yellow and the bar stands at the right edge.
TEST(Renderer, WallsAreSeeThroughAndFieldsHaveAColourBar) {
  const double x[] = {0}, y[] = {1.0}, z[] = {0}, r[] = {0.3}, speed[] = {1.0};
  const Vec3 v[] = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  const std::array<std::uint32_t, 3> t[] = {{0, 1, 2}, {0, 2, 3}};
  const double square_material[] = {0, 0}, fixed[] = {1, 1};
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.radius = r;
  d.vertices = v, d.triangles = t, d.triangle_scalar = square_material;
  const Image opaque = render(d, Style::kSpheres, looking_down_y(5), 200, 100);
  d.triangle_translucent = fixed;
  const Image see_through = render(d, Style::kSpheres, looking_down_y(5), 200, 100);
  Drawable alone = d;
  alone.triangles = {};
  const Image sphere = render(alone, Style::kSpheres, looking_down_y(5), 200, 100);
  const auto behind = see_through.at(100, 50), hidden = opaque.at(100, 50), bare = sphere.at(100, 50);
  EXPECT_NE(behind, hidden) << "the sphere shows through the wall";
  for (int c = 0; c < 3; ++c)  // a mix of the sphere and the wall
    EXPECT_NEAR(behind[c], 0.35f * hidden[c] + 0.65f * bare[c], 1e-5f);
  // By a field: the colour map's ends, and the bar.
  d.value = speed, d.value_min = 0, d.value_max = 1;
  const Image field = render(d, Style::kSpheres, looking_down_y(5), 200, 100);
  const auto low = colour_map(0), high = colour_map(1);
  EXPECT_LT(low[0] + low[1], low[2] + 0.1) << "dark blue";
  EXPECT_GT(high[0] + high[1], 1.8) << "yellow";
  const auto top = field.at(200 - 12, 100 / 8 + 2), bottom = field.at(200 - 12, 100 - 100 / 8 - 2);
  EXPECT_GT(top[1], bottom[1]) << "the bar: high values at the top";
}

TEST(Renderer, PicturesDoNotDependOnTheThreadCount) {
  std::vector<double> x, y, z, t;
  for (int i = 0; i < 500; ++i) {
    x.push_back(std::sin(i * 0.7)), y.push_back(std::cos(i * 1.3)), z.push_back(0.01 * i - 2.5), t.push_back(800 + 3 * i);
  }
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.scalar = t, d.uniform_radius = 0.1;
  for (Style s : {Style::kSpheres, Style::kFire, Style::kWater}) {
    set_thread_count(1);
    const Image a = render(d, s, looking_down_y(8), 160, 120);
    set_thread_count(2);
    const Image b = render(d, s, looking_down_y(8), 160, 120);
    set_thread_count(0);
    EXPECT_EQ(a.rgb, b.rgb);
  }
}

TEST(Renderer, BlackbodyColoursGoFromRedToWhite) {
  const auto cool = blackbody(1000), warm = blackbody(2000), hot = blackbody(6500);
  EXPECT_EQ(cool[0], 1.0);
  EXPECT_LT(cool[2], 0.05);
  EXPECT_GT(warm[2], cool[2]);
  EXPECT_GT(warm[1], cool[1]);
  EXPECT_GT(hot[2], 0.85);
  EXPECT_GT(hot[1], 0.9);
}

TEST(Renderer, HotFireIsBrighterThanCoolFire) {
  const double x[] = {-0.5, 0.5}, y[] = {0, 0}, z[] = {0, 0}, t[] = {900, 1800};
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.scalar = t, d.uniform_radius = 0.2;
  const Image img = render(d, Style::kFire, looking_down_y(4), 200, 100);
  auto sum = [](std::array<float, 3> c) { return c[0] + c[1] + c[2]; };
  const double focal = 50 / std::tan(20 * 3.14159265358979 / 180);
  const int left = 100 - int(0.5 / 4 * focal), right = 100 + int(0.5 / 4 * focal);
  EXPECT_GT(sum(img.at(right, 50)), 2 * sum(img.at(left, 50)));
  EXPECT_EQ(sum(img.at(0, 0)), 0.0f);  // black night
  EXPECT_GT(img.at(right, 50)[0], img.at(right, 50)[2]);  // fire is red to yellow
}

TEST(Renderer, WaterFromManyParticlesIsOneSurface) {
  std::vector<double> x, y, z;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) x.push_back(0.1 * i - 0.45), y.push_back(0.1 * j - 0.45), z.push_back(0.1 * k - 0.45);
  Drawable d;
  d.x = x, d.y = y, d.z = z, d.uniform_radius = 0.05;
  const Image water = render(d, Style::kWater, looking_down_y(4), 160, 160);
  const Image empty = render(Drawable{}, Style::kWater, looking_down_y(4), 160, 160);
  // Every pixel of the block's face is water (darker and bluer than the sky behind it).
  int holes = 0;
  for (int py = 60; py < 100; ++py)
    for (int px = 60; px < 100; ++px) {
      const auto c = water.at(px, py), b = empty.at(px, py);
      holes += !(c[0] < b[0] && c[2] > c[0]);
    }
  EXPECT_EQ(holes, 0);
  EXPECT_EQ(water.at(2, 2), empty.at(2, 2));
}

TEST(Renderer, WritesAPngThatDecodes) {
  Image img;
  img.width = 3, img.height = 2;
  img.rgb = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0.5f, 0.5f, 0.5f};
  const auto path = std::filesystem::temp_directory_path() / "cascade_test.png";
  write_png(path.string(), img);
  std::ifstream in(path, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 8u + 25u);
  EXPECT_EQ(std::vector<unsigned char>(bytes.begin(), bytes.begin() + 8),
            (std::vector<unsigned char>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'}));
  EXPECT_EQ(bytes[19], 3);  // width
  EXPECT_EQ(bytes[23], 2);  // height
  // The IDAT chunk follows IHDR (8 + 25 bytes): inflate it and check the pixels (sRGB).
  const std::size_t len = (std::size_t(bytes[33]) << 24) | (std::size_t(bytes[34]) << 16) | (std::size_t(bytes[35]) << 8) | bytes[36];
  ASSERT_EQ(std::string(bytes.begin() + 37, bytes.begin() + 41), "IDAT");
  std::vector<unsigned char> raw(2 * (1 + 9));
  uLongf size = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &size, bytes.data() + 41, static_cast<uLong>(len)), Z_OK);
  EXPECT_EQ(size, raw.size());
  EXPECT_EQ(raw[0], 0);  // no filter
  EXPECT_EQ((std::vector<unsigned char>(raw.begin() + 1, raw.begin() + 10)),
            (std::vector<unsigned char>{255, 0, 0, 0, 255, 0, 0, 0, 255}));
  EXPECT_EQ(raw[10 + 7], 188);  // 0.5 linear is 188 in sRGB
}

TEST(Renderer, TheFittedCameraSeesTheWholeBox) {
  const Camera c = fit_camera({0, 0, 0}, {1, 2, 3}, 16.0 / 9.0);
  const Image empty = render(Drawable{}, Style::kSpheres, c, 320, 180);
  // Each corner of the box, drawn alone, lights pixels inside the picture.
  for (int i = 0; i < 8; ++i) {
    const double x[] = {double(i & 1)}, y[] = {2.0 * ((i >> 1) & 1)}, z[] = {3.0 * ((i >> 2) & 1)};
    Drawable d;
    d.x = x, d.y = y, d.z = z, d.uniform_radius = 0.05;
    const Image img = render(d, Style::kSpheres, c, 320, 180);
    int lit = 0;
    for (int py = 0; py < 180; ++py)
      for (int px = 0; px < 320; ++px) lit += img.at(px, py) != empty.at(px, py);
    EXPECT_GT(lit, 0) << "corner " << i;
  }
}

}  // namespace
}  // namespace cascade::render

#include "cascade/render/surface.hpp"
#include <map>

namespace cascade::render {
namespace {

TEST(Surface, ABallOfParticlesGivesAClosedOutwardSurface) {
  const double dx = 0.1, R = 1.0;
  std::vector<double> x, y, z;
  for (int k = -12; k <= 12; ++k)
    for (int j = -12; j <= 12; ++j)
      for (int i = -12; i <= 12; ++i)
        if ((i * i + j * j + k * k) * dx * dx <= R * R) x.push_back(i * dx), y.push_back(j * dx), z.push_back(k * dx);
  const SurfaceMesh m = particle_surface(x, y, z, dx);
  ASSERT_GT(m.triangles.size(), 100u);
  // Closed and consistently oriented: every directed edge once, its reverse once.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) ++edges[{t[e], t[(e + 1) % 3]}];
  for (const auto& [e, count] : edges) {
    ASSERT_EQ(count, 1);
    ASSERT_EQ(edges.count({e.second, e.first}), 1u);
  }
  EXPECT_EQ(long(m.vertices.size()) - long(edges.size() / 2) + long(m.triangles.size()), 2);  // a sphere
  // The enclosed volume (divergence theorem) is positive and close to the particles' volume.
  double volume = 0, rmin = 1e9, rmax = 0;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
  }
  for (const Vec3& v : m.vertices) {
    const double r = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  }
  const double particles = double(x.size()) * dx * dx * dx;
  EXPECT_NEAR(volume, particles, 0.1 * particles);
  EXPECT_GT(rmin, R - 2 * dx);
  EXPECT_LT(rmax, R + 2 * dx);
}

}  // namespace
}  // namespace cascade::render
