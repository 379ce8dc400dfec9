// Seed 000's collideSpheres (the NVIDIA particles sample's pair law) over a lane type V: `double`
// (one pair: the per-particle body of spring_mass_bodies.hpp, host and device) or a lane world's
// simd::Vec8 (eight particles side by side: src/models/spring_mass_kernels.inl). Included without
// a guard into the namespace of each lane world, as dem/contact_model.inl is: `cascade` through
// spring_mass_bodies.hpp, `cascade::simd_<target>` per dispatched target. Each expression is
// written once, so every instantiation gives the same bits.

namespace spring_mass {

/// Both masks (for V = double two bools: `&` of two bools would be an int).
template <class M>
[[gnu::always_inline]] CASCADE_HD inline M both(const M& a, const M& b) {
  return a & b;
}
[[gnu::always_inline]] CASCADE_HD inline bool both(bool a, bool b) { return a && b; }

/// The law's constants: the spring k on the overlap with rest length `reach` = 2 r, the damping
/// c on the relative velocity, the shear kt on its tangential part, the attraction ka.
struct PairLaw {
  double k, c, kt, ka, reach;
};

/// The separation d = x_j − x_i, with the minimum image on the axes whose period is > 0
/// (`inv_period`: 1 / period there, 0 elsewhere).
template <class V>
[[gnu::always_inline]] CASCADE_HD inline void minimum_image(V& dx, V& dy, V& dz, const double* period,
                                                            const double* inv_period) {
  dx = dx - V(period[0]) * simd::vround(dx * V(inv_period[0]));
  dy = dy - V(period[1]) * simd::vround(dy * V(inv_period[1]));
  dz = dz - V(period[2]) * simd::vround(dz * V(inv_period[2]));
}

/// |d|² and whether the pair touches: closer than `reach`, and not coincident (no direction to
/// push along; also a lane group's padding, which names the particle itself).
template <class V>
struct Gap {
  V r2;
  simd::mask_t<V> touching;
};
template <class V>
[[gnu::always_inline]] CASCADE_HD inline Gap<V> gap(const V dx, const V dy, const V dz, const PairLaw& law) {
  const V r2 = dx * dx + dy * dy + dz * dz;
  return {r2, both(r2 < V(law.reach * law.reach), r2 > V(0.0))};
}

/// The force on particle i from j at separation d with relative velocity dv = v_j − v_i: Hooke
/// on the overlap, damping, shear and the attraction; zero where the pair does not touch.
template <class V>
struct Push {
  V x, y, z;
};
template <class V>
[[gnu::always_inline]] CASCADE_HD inline Push<V> collide_spheres(const V dx, const V dy, const V dz, const Gap<V> g,
                                                                  const V dvx, const V dvy, const V dvz,
                                                                  const PairLaw& law) {
  const V dist = simd::vsqrt(simd::select(g.touching, g.r2, V(1.0)));
  const V inv = V(1.0) / dist;
  const V ux = dx * inv, uy = dy * inv, uz = dz * inv;
  const V vn = dvx * ux + dvy * uy + dvz * uz;
  const V spring = V(-law.k) * (V(law.reach) - dist);
  const V fx = spring * ux + V(law.c) * dvx + V(law.kt) * (dvx - vn * ux) + V(law.ka) * dx;
  const V fy = spring * uy + V(law.c) * dvy + V(law.kt) * (dvy - vn * uy) + V(law.ka) * dy;
  const V fz = spring * uz + V(law.c) * dvz + V(law.kt) * (dvz - vn * uz) + V(law.ka) * dz;
  return {simd::select(g.touching, fx, V(0.0)), simd::select(g.touching, fy, V(0.0)),
          simd::select(g.touching, fz, V(0.0))};
}

}  // namespace spring_mass
