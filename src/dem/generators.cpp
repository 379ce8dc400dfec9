#include "cascade/dem/generators.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "cascade/core/checked.hpp"

namespace cascade {

namespace {

// A unit vector normal to `a` and a third completing the frame.
std::array<Vec3, 2> frame_of(const Vec3& a) {
  const Vec3 t = std::abs(a[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = cross(a, t);
  const double l = std::sqrt(dot(u, u));
  u = {u[0] / l, u[1] / l, u[2] / l};
  return {u, cross(a, u)};
}

}  // namespace

void validate_psd(const std::vector<std::array<double, 2>>& psd) {
  if (psd.size() < 2) throw GenerateError("psd", "a sieve curve needs at least two points [diameter, fraction]");
  for (std::size_t k = 0; k < psd.size(); ++k) {
    const double d = psd[k][0], f = psd[k][1];
    if (!(d > 0) || !std::isfinite(d)) throw GenerateError("psd", "point " + std::to_string(k + 1) + ": the diameter must be a positive number");
    if (!(f >= 0 && f <= 1)) throw GenerateError("psd", "point " + std::to_string(k + 1) + ": the mass fraction must be in [0, 1]");
    if (k > 0 && !(d > psd[k - 1][0]))
      throw GenerateError("psd", "point " + std::to_string(k + 1) + ": the diameters must increase");
    if (k > 0 && f < psd[k - 1][1])
      throw GenerateError("psd", "point " + std::to_string(k + 1) + ": the cumulative fractions must not decrease");
  }
  if (psd.back()[1] != 1.0) throw GenerateError("psd", "the last cumulative mass fraction must be 1");
}

double draw_radius(const RadiusDef& r, Random& rng) {
  if (!r.psd.empty()) {
    // Between points k and k+1 the mass is even in d, so the number density goes as d^-3: a
    // class is drawn by its share of the number, a diameter in it by the inverse of
    // N(d) ∝ d_k^-2 - d^-2. A class's number per unit mass is (a^-2 - b^-2) / (2 (b - a)).
    const auto& c = r.psd;
    double total = 0;
    for (std::size_t k = 0; k + 1 < c.size(); ++k) {
      const double a = c[k][0], b = c[k + 1][0];
      total += (c[k + 1][1] - c[k][1]) * (1 / (a * a) - 1 / (b * b)) / (2 * (b - a));
    }
    double pick = rng.uniform() * total;
    const double u = rng.uniform();
    for (std::size_t k = 0; k + 1 < c.size(); ++k) {
      const double a = c[k][0], b = c[k + 1][0];
      const double w = (c[k + 1][1] - c[k][1]) * (1 / (a * a) - 1 / (b * b)) / (2 * (b - a));
      if (pick < w || k + 2 == c.size()) {
        if (!(w > 0)) continue;
        const double inv2 = 1 / (a * a) - u * (1 / (a * a) - 1 / (b * b));
        return 0.5 * std::clamp(1 / std::sqrt(inv2), a, b);
      }
      pick -= w;
    }
    return 0.5 * c.back()[0];
  }
  if (r.min == r.max) return r.min;
  if (!r.lognormal) return rng.uniform(r.min, r.max);
  const double mu = 0.5 * std::log(r.min * r.max), sigma = 0.25 * std::log(r.max / r.min);
  for (;;) {
    const double x = std::exp(mu + sigma * rng.normal());
    if (x >= r.min && x <= r.max) return x;
  }
}

bool Cylinder::contains(const Vec3& x) const {
  const Vec3 d = sub(x, base);
  const double h = dot(d, axis);
  const Vec3 radial = sub(d, mul(axis, h));
  return h >= 0 && h <= length && dot(radial, radial) <= radius * radius;
}

Box Cylinder::bounds() const {
  Box b;
  for (int a = 0; a < 3; ++a) {
    const double spread = radius * std::sqrt(std::max(0.0, 1 - axis[a] * axis[a]));
    const double end = base[a] + length * axis[a];
    b.min[a] = std::min(base[a], end) - spread, b.max[a] = std::max(base[a], end) + spread;
  }
  return b;
}

Box SweptFace::bounds() const {
  Box b{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (const auto& t : triangles)
    for (const Vec3& v : t)
      for (const Vec3& p : {v, add(v, mul(direction, length))})
        for (int a = 0; a < 3; ++a) b.min[a] = std::min(b.min[a], p[a]), b.max[a] = std::max(b.max[a], p[a]);
  return b;
}

double SweptFace::area() const {
  double total = 0;
  for (const auto& t : triangles) {
    const Vec3 c = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    total += 0.5 * std::sqrt(dot(c, c));
  }
  return total;
}

GeneratedSpheres generate_lattice(const LatticeDef& def, Random& rng) {
  GeneratedSpheres out;
  for_each_lattice_sphere(def, rng, [&](Vec3 c, double r) {
    out.centre.push_back(c);
    out.radius.push_back(r);
  });
  return out;
}

void for_each_lattice_sphere(const LatticeDef& def, Random& rng, const std::function<void(Vec3, double)>& f) {
  const double r_max = def.radius.max, spacing = def.spacing;
  const Vec3 lo = def.region.min, hi = def.region.max;
  if (spacing < 2.0 * r_max)
    throw GenerateError("spacing", "spacing " + std::to_string(spacing) + " is below the largest diameter " +
                                       std::to_string(2.0 * r_max) + ": the particles would overlap");
  std::uint64_t cells[3];
  for (int a = 0; a < 3; ++a) {
    const double room = hi[a] - lo[a] - 2.0 * r_max;
    const auto along = room < 0 ? std::optional<std::uint64_t>(0) : count_from_double(room / spacing + 1e-9, kMaxGenerated);
    if (!along) throw GenerateError("", "the lattice would hold more than 10^8 particles");
    cells[a] = room < 0 ? 0 : *along + 1;
  }
  if (!checked_product({cells[0], cells[1], cells[2]}, kMaxGenerated))
    throw GenerateError("", "the lattice would hold more than 10^8 particles");
  for (std::uint64_t k = 0; k < cells[2]; ++k)
    for (std::uint64_t j = 0; j < cells[1]; ++j)
      for (std::uint64_t i = 0; i < cells[0]; ++i) {
        const double r = draw_radius(def.radius, rng);
        f({lo[0] + r_max + spacing * double(i), lo[1] + r_max + spacing * double(j), lo[2] + r_max + spacing * double(k)},
          r);
      }
}

std::vector<Wall> box_walls(const Box& box, int material, const std::string& label) {
  static const char* kFace[6] = {"x-min", "x-max", "y-min", "y-max", "z-min", "z-max"};
  std::vector<Wall> walls;
  for (int a = 0; a < 3; ++a) {
    Vec3 n{0, 0, 0};
    n[a] = 1.0;
    walls.push_back(Wall{box.min, n, material, label + " " + kFace[2 * a]});
    n[a] = -1.0;
    walls.push_back(Wall{box.max, n, material, label + " " + kFace[2 * a + 1]});
  }
  return walls;
}

GeneratedSpheres generate_random_packing(const RandomPackingDef& def, Random& rng, const ExistingSpheres& existing) {
  const std::uint64_t wanted = def.count;
  if (wanted > kMaxGenerated)
    throw GenerateError("count", "count " + std::to_string(wanted) + " is above the limit of 10^8 particles");
  const Box region = def.cylinder ? def.cylinder->bounds() : def.face ? def.face->bounds() : def.region;
  // A face: its triangles' cumulative areas, to pick one by area.
  std::vector<double> cumulative;
  if (def.face) {
    double total = 0;
    for (const auto& t : def.face->triangles) {
      const Vec3 c = cross(sub(t[1], t[0]), sub(t[2], t[0]));
      cumulative.push_back(total += 0.5 * std::sqrt(dot(c, c)));
    }
    if (!(total > 0)) throw GenerateError("", "the face has no area");
  }
  const Vec3 lo = region.min, hi = region.max;
  std::array<Vec3, 2> across{};
  if (def.cylinder) across = frame_of(def.cylinder->axis);
  // Random sequential addition with a coarse grid of the spheres placed so far (existing ones
  // and this generator's; cells fit the largest pair).
  double existing_max = 0.0;
  for (double r : existing.radius) existing_max = std::max(existing_max, r);
  const double cell = 2.0 * std::max(def.radius.max, existing_max);
  constexpr std::uint64_t kMaxBins = 50'000'000;
  std::uint64_t dims[3];
  for (int a = 0; a < 3; ++a) {
    const auto along = count_from_double((hi[a] - lo[a]) / cell, kMaxBins);
    if (!along) throw GenerateError("", "the region is too large for random placement at this radius");
    dims[a] = std::max<std::uint64_t>(1, *along);
  }
  if (!checked_product({dims[0], dims[1], dims[2]}, kMaxBins))
    throw GenerateError("", "the region is too large for random placement at this radius");
  std::vector<std::vector<std::size_t>> bins(dims[0] * dims[1] * dims[2]);
  auto bin_of = [&](const Vec3& x, int a) {
    return std::min<std::uint64_t>(dims[a] - 1, static_cast<std::uint64_t>(std::max(0.0, (x[a] - lo[a]) / cell)));
  };
  const std::size_t n_old = existing.x.size();
  GeneratedSpheres out;
  // Sphere q: an existing one below n_old, else this generator's q - n_old.
  auto centre = [&](std::size_t q) {
    return q < n_old ? Vec3{existing.x[q], existing.y[q], existing.z[q]} : out.centre[q - n_old];
  };
  auto radius_of = [&](std::size_t q) { return q < n_old ? existing.radius[q] : out.radius[q - n_old]; };
  for (std::size_t q = 0; q < n_old; ++q) {
    const Vec3 at = centre(q);
    bins[bin_of(at, 0) + dims[0] * (bin_of(at, 1) + dims[1] * bin_of(at, 2))].push_back(q);
  }
  std::uint64_t attempts = 0, placed = 0, tests = 0;
  const std::uint64_t max_attempts = 1000 + 200 * wanted;
  // The overlap tests too are bounded: spheres much larger than the region, or crowded into a
  // few bins, would otherwise cost every attempt a look at all placed so far (a scene that
  // asks the impossible must be refused in a moment, not after minutes).
  const std::uint64_t max_tests = 1'000'000 + 2000 * wanted;
  while (placed < wanted) {
    if (++attempts > max_attempts || tests > max_tests) {
      if (def.best_effort) break;
      throw GenerateError("", "could place only " + std::to_string(placed) + " of " + std::to_string(wanted) +
                                  " particles without overlap in the region; enlarge it or lower 'count'");
    }
    const double r = draw_radius(def.radius, rng);
    Vec3 x;
    bool fits = true;
    if (def.cylinder) {
      // Uniform in the cylinder shrunk by r: radius sqrt(u), angle, height.
      const Cylinder& c = *def.cylinder;
      if (c.radius < r || c.length < 2.0 * r) throw GenerateError("", "the region is smaller than one particle");
      const double rho = (c.radius - r) * std::sqrt(rng.uniform()), phi = 2.0 * 3.14159265358979323846 * rng.uniform();
      const double h = rng.uniform(r, c.length - r);
      const double u = rho * std::cos(phi), v = rho * std::sin(phi);
      for (int a = 0; a < 3; ++a) x[a] = c.base[a] + h * c.axis[a] + u * across[0][a] + v * across[1][a];
    } else if (def.face) {
      // A triangle by area, a point uniform in it (the square-root map), then the height.
      const SweptFace& f = *def.face;
      if (f.length < 2.0 * r) throw GenerateError("", "the layer in front of the face is thinner than one particle");
      const double pick = rng.uniform() * cumulative.back();
      const std::size_t t = std::min<std::size_t>(
          static_cast<std::size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin()),
          cumulative.size() - 1);
      const double s = std::sqrt(rng.uniform()), w = rng.uniform(), h = rng.uniform(r, f.length - r);
      const auto& tri = f.triangles[t];
      for (int a = 0; a < 3; ++a)
        x[a] = (1 - s) * tri[0][a] + s * (1 - w) * tri[1][a] + s * w * tri[2][a] + h * f.direction[a];
    } else {
      for (int a = 0; a < 3; ++a) {
        if (hi[a] - lo[a] < 2.0 * r) fits = false;
        x[a] = rng.uniform(lo[a] + r, hi[a] - r);
      }
      if (!fits) throw GenerateError("", "the region is smaller than one particle");
    }
    const std::uint64_t b[3] = {bin_of(x, 0), bin_of(x, 1), bin_of(x, 2)};
    for (std::uint64_t k = b[2] ? b[2] - 1 : 0; fits && k <= std::min(b[2] + 1, dims[2] - 1); ++k)
      for (std::uint64_t j = b[1] ? b[1] - 1 : 0; fits && j <= std::min(b[1] + 1, dims[1] - 1); ++j)
        for (std::uint64_t i = b[0] ? b[0] - 1 : 0; fits && i <= std::min(b[0] + 1, dims[0] - 1); ++i)
          for (std::size_t q : bins[i + dims[0] * (j + dims[1] * k)]) {
            ++tests;
            const Vec3 c = centre(q);
            const double dx = c[0] - x[0], dy = c[1] - x[1], dz = c[2] - x[2];
            const double reach = radius_of(q) + r;
            if (dx * dx + dy * dy + dz * dz < reach * reach) {
              fits = false;
              break;
            }
          }
    if (!fits) continue;
    bins[b[0] + dims[0] * (b[1] + dims[1] * b[2])].push_back(n_old + out.centre.size());
    out.centre.push_back(x);
    out.radius.push_back(r);
    ++placed;
  }
  return out;
}

}  // namespace cascade
