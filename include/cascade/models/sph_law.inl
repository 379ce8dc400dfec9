// The weakly compressible SPH pair terms over a lane type V: `double` (one partner: the
// per-particle bodies of sph_bodies.hpp, host and device) or a lane world's simd::Vec8 (eight
// partners of one particle side by side: src/models/sph_kernels.inl). Included without a guard
// into the namespace of each lane world, as spring_mass_law.inl is. Each expression is written
// once, so every instantiation gives the same bits.

namespace sph {

/// The constants of the pair terms: the kernel's support h (as h² and 1/h) and Monaghan's
/// artificial viscosity α c h_s over (r² + η²), h_s = h / 2, η² = 0.01 h_s².
struct PairLaw {
  double h2, inv_h, alpha_c_hs, eta2;
};

/// W / σ of the Wendland C2 kernel at r² < h²: (1 − q)⁴ (1 + 4 q), q = r / h.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline V kernel_shape(const V r2, const PairLaw& law) {
  const V u = simd::vsqrt(r2) * V(law.inv_h), t = V(1.0) - u, t2 = t * t;
  return t2 * t2 * (V(1.0) + V(4.0) * u);
}

/// The pair's acceleration term over −20 σ m / h² (times d = x_j − x_i): the symmetric pressure
/// gradient p_i/ρ_i² + p_j/ρ_j² and the viscosity of an approaching pair (v_ij · d = vr < 0),
/// times (1 − q)³ — dW/dr / r without its constant.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline V pair_push(const V p_rho2_i, const V p_rho2_j, const V rho_i, const V rho_j,
                                                     const V vr, const V r2, const PairLaw& law) {
  const V t = V(1.0) - simd::vsqrt(r2) * V(law.inv_h);
  const V visc = V(law.alpha_c_hs) * simd::vmax(-vr, V(0.0)) / ((r2 + V(law.eta2)) * V(0.5) * (rho_i + rho_j));
  return (p_rho2_i + p_rho2_j + visc) * (t * t * t);
}

}  // namespace sph
