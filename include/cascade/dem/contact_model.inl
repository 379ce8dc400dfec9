// The contact law's evaluators (contact_model.hpp says what they are), included without a guard
// into the namespace of each lane world: `cascade` for the compile-time target
// (contact_model.hpp), `cascade::simd_<target>` for the kernels dispatched at run time
// (src/dem/contact_batch_targets.hpp); `simd::` is that world's lane vocabulary.

namespace contact {


using simd::select;
using simd::vmax;
using simd::vsqrt;

inline constexpr double kPi = 3.14159265358979323846;

/// Both masks (for V = double, a bool: `&` of two bools would be an int).
template <class M>
[[gnu::always_inline]] CASCADE_HD inline M both(const M& a, const M& b) {
  return a & b;
}
[[gnu::always_inline]] CASCADE_HD inline bool both(bool a, bool b) { return a && b; }
/// Either mask (lane-wise or).
template <class M>
[[gnu::always_inline]] CASCADE_HD inline M either(const M& a, const M& b) {
  return a | b;
}
[[gnu::always_inline]] CASCADE_HD inline bool either(bool a, bool b) { return a || b; }

/// Three components, each a lane value.
template <class V>
struct Lanes3 {
  V x, y, z;
};
template <class V>
[[gnu::always_inline]] CASCADE_HD inline V dot(const Lanes3<V>& a, const Lanes3<V>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
/// a × b, component by component as the textbook writes it.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline Lanes3<V> cross(const Lanes3<V>& a, const Lanes3<V>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// What a contact point is, seen from body A: the overlap δ > 0, the unit normal from A to B,
/// the velocity of B's contact point relative to A's, the relative spin ω_A − ω_B (rolling),
/// the effective radius and mass, A's lever (centre to contact point, along n) and B's, and
/// 1/I_A + 1/I_B (rolling limiter). `linear_kn`: the linear law's k_n for this pair (a pow:
/// computed where it is cheap), unused by Hertz.
template <class V>
struct ContactPoint {
  V delta;
  Lanes3<V> n, v_rel, w_rel;
  V r_star, m_star, lever_a, lever_b, inv_inertia_sum, linear_kn;
};

/// The pair's coefficients, lane by lane (PairCoefficients).
template <class V>
struct Coefficients {
  V e_star, g_star, damping, tangential_damping_ratio, friction, rolling_friction, cohesion;
  V bridge_tension{0.0}, bridge_volume{0.0}, rupture{0.0}, adhesion{0.0};
  CASCADE_HD static Coefficients of(const PairCoefficients& c) {
    return {V(c.e_star), V(c.g_star), V(c.damping), V(c.tangential_damping_ratio), V(c.friction),
            V(c.rolling_friction), V(c.cohesion), V(c.bridge_tension), V(c.bridge_volume), V(c.rupture),
            V(c.adhesion)};
  }
};

/// What a normal model gives the others at overlap δ.
template <class V>
struct Stiffness {
  V fn_elastic;  ///< elastic normal force
  V kt;          ///< tangential spring stiffness
  V gamma_n;     ///< normal dashpot
  V gamma_t;     ///< tangential dashpot
};

/// Hertz normal force with Mindlin's no-slip tangential stiffness; damping after Tsuji et al.
/// (1992), scaled so that the restitution is exactly e (docs/dem.md).
struct Hertz {
  template <class V>
  [[gnu::always_inline]] CASCADE_HD static Stiffness<V> stiffness(const ContactPoint<V>& p, const Coefficients<V>& c,
                                                       double /*tangential_ratio*/) {
    const V root = vsqrt(p.r_star * p.delta);
    const V fn_elastic = V(4.0 / 3.0) * c.e_star * root * p.delta;
    const V sn = V(2.0) * c.e_star * root;
    const V kt = V(8.0) * c.g_star * root;
    const V gamma_n = c.damping * vsqrt(V(2.0 / 3.0) * p.m_star * sn);
    return {fn_elastic, kt, gamma_n, gamma_n * c.tangential_damping_ratio};
  }
};

/// Linear spring-dashpot (Cundall & Strack 1979): k_n given or derived, k_t = ratio · k_n.
struct Linear {
  template <class V>
  [[gnu::always_inline]] CASCADE_HD static Stiffness<V> stiffness(const ContactPoint<V>& p, const Coefficients<V>& c,
                                                       double tangential_ratio) {
    const V kn = p.linear_kn;
    const V kt = V(tangential_ratio) * kn;
    return {kn * p.delta, kt, c.damping * vsqrt(p.m_star * kn), c.damping * vsqrt(p.m_star * kt)};
  }
};

/// The normal model of a ContactLaw.
template <ContactLaw kLaw>
using NormalModel = std::conditional_t<kLaw == ContactLaw::kHertzMindlin, Hertz, Linear>;

/// Elastic force minus the dashpot, clamped at zero: contacts push, never pull.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline V viscoelastic_normal(const Stiffness<V>& k, const V& vn) {
  const V fn = k.fn_elastic - k.gamma_n * vn;
  return select(fn > V(0.0), fn, V(0.0));
}

/// Mindlin's tangential spring with history and the Coulomb cone: the spring ξ (B's tangential
/// displacement relative to A) is turned into the tangent plane keeping its length, advanced by
/// v_t dt; the force is k_t ξ + γ_t v_t, and in gross sliding it is put on the cone with the
/// spring alone holding it (docs/dem.md "The tangential dashpot in sliding"). Returns the
/// tangential force on A; advances `spring` in place; `turned`: the spring once turned, before
/// the step's advance (what it held: the energy ledger's start).
template <class V>
[[gnu::always_inline]] CASCADE_HD inline Lanes3<V> mindlin_tangential(Lanes3<V>& spring, const Lanes3<V>& n, const Lanes3<V>& vt,
                                                           const Stiffness<V>& k, const V& limit, double dt,
                                                           Lanes3<V>& turned) {
  V x0 = spring.x, x1 = spring.y, x2 = spring.z;
  const V xi_len2 = x0 * x0 + x1 * x1 + x2 * x2;
  const auto has_length = xi_len2 > V(0.0);
  const V along = x0 * n.x + x1 * n.y + x2 * n.z;
  const V p0 = x0 - along * n.x, p1 = x1 - along * n.y, p2 = x2 - along * n.z;
  x0 = select(has_length, p0, x0), x1 = select(has_length, p1, x1), x2 = select(has_length, p2, x2);
  const V len2 = x0 * x0 + x1 * x1 + x2 * x2;
  const auto rescale = both(has_length, len2 > V(0.0));
  const V scale = vsqrt(xi_len2 / select(rescale, len2, V(1.0)));
  x0 = select(rescale, x0 * scale, x0), x1 = select(rescale, x1 * scale, x1), x2 = select(rescale, x2 * scale, x2);
  turned = {x0, x1, x2};
  const V step(dt);
  x0 = x0 + vt.x * step, x1 = x1 + vt.y * step, x2 = x2 + vt.z * step;
  V ft0 = k.kt * x0 + k.gamma_t * vt.x, ft1 = k.kt * x1 + k.gamma_t * vt.y, ft2 = k.kt * x2 + k.gamma_t * vt.z;
  // Setting the spring to (cone - dashpot) / k_t instead would leave it pointing against the
  // slip when the dashpot outweighs the cone (the first steps of a damped impact), and once
  // k_t ~ sqrt(delta) grows the clipped force lands on the wrong side: friction along the slip.
  const V ft_len2 = ft0 * ft0 + ft1 * ft1 + ft2 * ft2;
  const auto slide = ft_len2 > limit * limit;
  if (!simd::any(slide)) {  // no lane slides: the cone's square root and division are not needed
    spring = {x0, x1, x2};
    return {ft0, ft1, ft2};
  }
  // 1 / k_t does not wait for the force: off the chain of square root and division that does.
  const auto has_kt = k.kt > V(0.0);
  const V inv_kt = select(has_kt, V(1.0) / select(has_kt, k.kt, V(1.0)), V(0.0));
  const V ft_len = vsqrt(ft_len2);
  const auto has_force = ft_len > V(0.0);
  const V cone = select(has_force, limit / select(has_force, ft_len, V(1.0)), V(0.0));
  const V s0 = ft0 * cone, s1 = ft1 * cone, s2 = ft2 * cone;
  ft0 = select(slide, s0, ft0), ft1 = select(slide, s1, ft1), ft2 = select(slide, s2, ft2);
  spring = {select(slide, s0 * inv_kt, x0), select(slide, s1 * inv_kt, x1), select(slide, s2 * inv_kt, x2)};
  return {ft0, ft1, ft2};
}

/// JKR adhesion (Johnson, Kendall & Roberts 1971) at overlap δ: the contact radius a and the
/// elastic normal force, attraction included. With a0 the contact radius at zero load,
/// a0³ = 9π w R*² / (2 E*), and y = √(a / a0), the overlap in units of a0²/R* is
/// Δ = y⁴ − (2/3) y and the force in units of 6π w R* is y⁶ − y³ (its minimum, −1/4, is the
/// pull-off force 1.5 π w R* under load control). A contact forms when the surfaces touch
/// (δ > 0) and holds, drawn out into a neck, until Δ falls to its minimum
/// Δc = −6^{−1/3} / 2 (δc = −(3/4) (π² w² R* / E*²)^{1/3}): the hysteresis the caller keeps
/// in `was_attached`. y is the largest root, found by 10 Newton steps from above (g(y) =
/// y⁴ − (2/3) y − Δ is convex and increasing there: the steps descend monotonically; to
/// 1e-16 except within 1 % of Δc, where the root is double and they slow down).
inline constexpr double kJkrBreak = -0.27516060407455223;  // Δc = −(1/2) 6^{−1/3}

template <class V>
struct Jkr {
  simd::mask_t<V> attached;
  V a, fn_elastic;
};

template <class V>
[[gnu::always_inline]] CASCADE_HD inline Jkr<V> jkr_normal(const V delta, const V r_star, const Coefficients<V>& c,
                                                const simd::mask_t<V> was_attached) {
  const auto on = c.adhesion > V(0.0);
  const V a0 = simd::vcbrt(V(4.5 * kPi) * c.adhesion * r_star * r_star / c.e_star);
  const V unit = select(on, r_star / select(on, a0 * a0, V(1.0)), V(0.0));  // 1 / (a0² / R*)
  const V big_delta = delta * unit;
  const V target = vmax(big_delta, V(kJkrBreak));  // below Δc there is no root: Newton stays defined
  const V q = vsqrt(vsqrt(vmax(target, V(0.0))));
  const V q_safe = vmax(q, V(0.5));
  V y = vmax(V(1.0), q + V(1.0 / 3.0) / (q_safe * q_safe));  // g(y) >= 0 (docs/dem.md)
  for (int step = 0; step < 10; ++step) {
    const V y3 = y * y * y;
    y = y - (y3 * y - V(2.0 / 3.0) * y - target) / (V(4.0) * y3 - V(2.0 / 3.0));
  }
  const V y3 = y * y * y;
  Jkr<V> j;
  j.attached = both(on, either(delta > V(0.0), both(was_attached, big_delta > V(kJkrBreak))));
  j.a = a0 * y * y;
  j.fn_elastic = V(6.0 * kPi) * c.adhesion * r_star * (y3 * y3 - y3);
  return j;
}

/// Whether a stored spring says "attached": any component non-zero, or the mark (−0, +0, +0)
/// an attached contact with a zero spring is stored as (negated, as the partner sees it, it is
/// still marked). Only JKR contacts apart need it: one touching is attached anyway.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline simd::mask_t<V> spring_marked(const Lanes3<V>& s) {
  return either(either(either(s.x != V(0.0), s.y != V(0.0)), either(s.z != V(0.0), simd::sign_set(s.x))),
                either(simd::sign_set(s.y), simd::sign_set(s.z)));
}

/// What a contact gives: the force on A (on B: exactly its negative), the torques on A and
/// on B, the normal force F_n >= 0, the spring advanced by one step and the energy the step
/// dissipated (J; callers that do not keep it leave its few operations to the compiler to drop):
///   normal: (F_elastic − F_n) v_n dt — the dashpot, and what the clamp at zero lets go;
///   tangential: the force's work over the drift less what the spring now holds more,
///     Δ(k_t |ξ|² / 2) — the dashpot and the slip on the cone;
///   rolling: M |ω_rel| dt.
/// Adhesion and bridges are left out: their forces are conservative until a neck or a bridge
/// breaks (docs/dem.md "The energy ledger").
template <class V>
struct ContactForces {
  Lanes3<V> force, torque_a, torque_b;
  V fn;
  Lanes3<V> spring;
  V dissipated;
};

/// The whole law at one contact point: kLaw's normal model, the viscoelastic normal force, the
/// tangential spring (advanced in place), with kLedger the energy dissipated, and, with kExtras, JKR adhesion (Hertz–Mindlin), the SJKR cohesion and the rolling
/// torque (without, no pair has cohesion or rolling friction and the terms are left out). `tangential_ratio`: the linear law's
/// k_t / k_n. Arguments by value: no aliasing for the compiler to fear, and the form a GPU
/// kernel or a `#pragma omp simd` loop body handles best (there a local whose address is taken
/// becomes an array per lane, which GCC 12 does not vectorise).
template <ContactLaw kLaw, bool kExtras, bool kLedger = true, class V>
[[gnu::always_inline]] CASCADE_HD inline ContactForces<V> evaluate(const ContactPoint<V> p_in, const Coefficients<V> c,
                                                        double tangential_ratio, double dt, const Lanes3<V> spring) {
  // With liquid bridges a pair may be evaluated apart (δ < 0, within the rupture distance):
  // the solid law then sees no overlap, no spring (below), and only the bridge pulls.
  ContactPoint<V> p = p_in;
  if constexpr (kExtras) p.delta = select(p_in.delta > V(0.0), p_in.delta, V(0.0));
  Stiffness<V> k = NormalModel<kLaw>::stiffness(p, c, tangential_ratio);
  const V vn = dot(p.v_rel, p.n);
  V fn = viscoelastic_normal(k, vn);
  V fn_elastic = k.fn_elastic;  // the ledger's conservative part of fn
  V load = fn;  // what the Coulomb cone and the rolling torque scale with
  auto bonded = p_in.delta > V(0.0);  // the spring is kept (kExtras)
  auto zero_marked = V(1.0) < V(0.0);  // attached with a zero spring: stored marked
  if constexpr (kExtras && kLaw == ContactLaw::kHertzMindlin) {
    // JKR pairs: its force and contact radius instead of Hertz's, Hertz's damping and Mindlin's
    // stiffness at that radius, no clamp (the neck pulls), and the cone and rolling scaled by
    // |F + 2 F_pull-off| (Thornton & Yin 1991, as LAMMPS GRANULAR's jkr).
    const auto jkr = c.adhesion > V(0.0);
    if (simd::any(jkr)) {
      const Jkr<V> j = jkr_normal(p_in.delta, p.r_star, c, spring_marked(spring));
      const V gamma_n = c.damping * vsqrt(V(4.0 / 3.0) * p.m_star * c.e_star * j.a);
      const V fn_jkr = j.fn_elastic - gamma_n * vn;
      const V shifted = j.fn_elastic + V(3.0 * kPi) * c.adhesion * p.r_star;
      const auto on = j.attached;
      k.kt = select(jkr, select(on, V(8.0) * c.g_star * j.a, V(0.0)), k.kt);
      k.gamma_n = select(jkr, select(on, gamma_n, V(0.0)), k.gamma_n);
      k.gamma_t = select(jkr, select(on, gamma_n * c.tangential_damping_ratio, V(0.0)), k.gamma_t);
      fn = select(jkr, select(on, fn_jkr, V(0.0)), fn);
      fn_elastic = select(jkr, select(on, j.fn_elastic, V(0.0)), fn_elastic);
      load = select(jkr, select(on, select(shifted < V(0.0), V(0.0) - shifted, shifted), V(0.0)), load);
      bonded = either(both(jkr, on), both(!jkr, bonded));
      zero_marked = on;
    }
  }
  const Lanes3<V> vt{p.v_rel.x - vn * p.n.x, p.v_rel.y - vn * p.n.y, p.v_rel.z - vn * p.n.z};
  ContactForces<V> out;
  out.spring = spring;
  V rolled(0.0);  // the rolling torque's power
  Lanes3<V> turned;
  const Lanes3<V> ft = mindlin_tangential(out.spring, p.n, vt, k, c.friction * load, dt, turned);
  out.fn = fn;
  out.force = {ft.x - fn * p.n.x, ft.y - fn * p.n.y, ft.z - fn * p.n.z};
  const Lanes3<V> arm = cross(p.n, ft);  // the torque of ft about a centre at lever 1 along n
  out.torque_a = {p.lever_a * arm.x, p.lever_a * arm.y, p.lever_a * arm.z};
  out.torque_b = {p.lever_b * arm.x, p.lever_b * arm.y, p.lever_b * arm.z};
  if constexpr (kExtras) {
    // SJKR cohesion: an attraction k A towards B over the contact area A — of the two spheres'
    // intersection circle (B's radius lever_b > 0, as LIGGGHTS' cohesion sjkr) or of a sphere
    // cut by a plane (lever_b = 0: a wall or a mesh face). Pairs without it keep their bits.
    const V ra = p.lever_a, rb = p.lever_b;
    const auto sphere = rb > V(0.0);
    const V dist = ra + rb - p.delta;
    const V dist_safe = select(sphere, dist, V(1.0));
    const V pair_area = V(0.25 * 3.14159265358979323846) * p.delta * (dist + ra - rb) * (dist - ra + rb) *
                        (dist + ra + rb) / (dist_safe * dist_safe);
    const V plane_area = V(3.14159265358979323846) * p.delta * (V(2.0) * ra - p.delta);
    V pull = c.cohesion * select(sphere, pair_area, plane_area);
    // The liquid bridge (Willett et al. 2000): F = 2π R γ cos θ / (1 + 2.1 S + 10 S²) with
    // S = (s/2) √(R/V), s the gap, R = 2 r* (a sphere on a plane: 2 r), until s reaches the
    // rupture distance; in contact s = 0.
    const V gap = select(p_in.delta < V(0.0), -p_in.delta, V(0.0));
    const auto wet = c.bridge_volume > V(0.0);
    const V radius = V(2.0) * p.r_star;
    const V s_plus = V(0.5) * gap * vsqrt(radius / select(wet, c.bridge_volume, V(1.0)));
    const V bridge = c.bridge_tension * radius / (V(1.0) + V(2.1) * s_plus + V(10.0) * s_plus * s_plus);
    pull = pull + select(both(wet, gap < c.rupture), bridge, V(0.0));
    const auto cohesive = either(both(c.cohesion > V(0.0), p_in.delta > V(0.0)), wet);
    const Lanes3<V> f = out.force;
    out.force = {select(cohesive, f.x + pull * p.n.x, f.x), select(cohesive, f.y + pull * p.n.y, f.y),
                 select(cohesive, f.z + pull * p.n.z, f.z)};
    // Apart, the spring is let go (it starts afresh at the next touch) unless a JKR neck holds;
    // an attached contact whose spring is zero is stored marked (spring_marked).
    out.spring = {select(bonded, out.spring.x, V(0.0)), select(bonded, out.spring.y, V(0.0)),
                  select(bonded, out.spring.z, V(0.0))};
    const auto unmarked = !spring_marked(out.spring);
    out.spring.x = select(both(zero_marked, unmarked), V(-0.0), out.spring.x);
    // Rolling friction: a torque of magnitude μ_r r* F_n against the relative rotation,
    // limited so that it cannot reverse it within one step; B sees the opposite spin.
    const Lanes3<V> u = p.w_rel;
    const V w = vsqrt(dot(u, u));
    const auto roll = both(c.rolling_friction > V(0.0), w > V(0.0));
    const V w_safe = select(roll, w, V(1.0));
    V m = c.rolling_friction * p.r_star * load;
    const V cap = w / (V(dt) * p.inv_inertia_sum);
    m = select(cap < m, cap, m);
    const Lanes3<V> a = out.torque_a, b = out.torque_b;
    out.torque_a = {select(roll, a.x - m * u.x / w_safe, a.x), select(roll, a.y - m * u.y / w_safe, a.y),
                    select(roll, a.z - m * u.z / w_safe, a.z)};
    out.torque_b = {select(roll, b.x - m * -u.x / w_safe, b.x), select(roll, b.y - m * -u.y / w_safe, b.y),
                    select(roll, b.z - m * -u.z / w_safe, b.z)};
    rolled = select(roll, m * w, V(0.0));
  }
  if constexpr (!kLedger) {
    out.dissipated = V(0.0);  // (the force pass without the energy ledger: none of its operations)
  } else {
    // The ledger: the step's work on the relative motion less what the springs now hold more.
    // The tangential spring held k_t |ξ|² / 2 with k_t at the overlap before the drift
    // (δ + v_n dt: Hertz's k_t grows with it; JKR lanes take this step's). Its force acts, in
    // velocity Verlet, over half of this drift and half of the next: its work over the drift is
    // the mean of the last and this step's spring force times v_t dt, not this step's alone
    // (which would count k_t |v_t dt|² / 2 a step as lost, first order in dt).
    const V step(dt);
    V kt_before = k.kt;
    if constexpr (kLaw == ContactLaw::kHertzMindlin) {
      const V hertz = V(8.0) * c.g_star * vsqrt(p.r_star * vmax(p.delta + vn * step, V(0.0)));
      if constexpr (kExtras)
        kt_before = select(c.adhesion > V(0.0), k.kt, hertz);
      else
        kt_before = hertz;
    }
    const Lanes3<V> xi = out.spring;
    const V held = k.kt * dot(xi, xi) - kt_before * dot(turned, turned);
    const Lanes3<V> grown{k.kt * xi.x - kt_before * turned.x, k.kt * xi.y - kt_before * turned.y,
                          k.kt * xi.z - kt_before * turned.z};
    // A contact that began during this drift (apart before it: δ + v_n dt < 0) was in contact
    // over δ of it: the step's rates count for that part.
    const V approach = V(0.0) - vn * step;
    const V part = select(approach > p.delta, p.delta / select(approach > p.delta, approach, V(1.0)), V(1.0));
    out.dissipated = ((fn_elastic - fn) * vn + dot(ft, vt) - V(0.5) * dot(grown, vt) + rolled) * step * part -
                     V(0.5) * held;
  }
  return out;
}

/// Kinematics of a contact between spheres i (A) and j (B) with centre offset d = x_j − x_i,
/// |d|² = d2 < (r_i + r_j)²: contact-point velocities with levers +r_i and −r_j.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline ContactPoint<V> sphere_pair(const Lanes3<V> d, const V d2, const Lanes3<V> vi,
                                                          const Lanes3<V> wi, const V ri, const V inv_mass_i,
                                                          const V inv_inertia_i, const Lanes3<V> vj,
                                                          const Lanes3<V> wj, const V rj, const V inv_mass_j,
                                                          const V inv_inertia_j) {
  ContactPoint<V> p;
  const V reach = ri + rj;
  const V dist = vsqrt(d2);
  const V inv_dist = V(1.0) / dist;
  p.delta = reach - dist;
  p.n = {d.x * inv_dist, d.y * inv_dist, d.z * inv_dist};
  const Lanes3<V> ai = cross(wi, p.n), aj = cross(wj, p.n);
  const V lj = -rj;
  const Lanes3<V> ci{vi.x + ri * ai.x, vi.y + ri * ai.y, vi.z + ri * ai.z};
  const Lanes3<V> cj{vj.x + lj * aj.x, vj.y + lj * aj.y, vj.z + lj * aj.z};
  p.v_rel = {cj.x - ci.x, cj.y - ci.y, cj.z - ci.z};
  p.w_rel = {wi.x - wj.x, wi.y - wj.y, wi.z - wj.z};
  p.r_star = ri * rj / reach;
  p.m_star = V(1.0) / (inv_mass_i + inv_mass_j);
  p.lever_a = ri;
  p.lever_b = rj;
  p.inv_inertia_sum = inv_inertia_i + inv_inertia_j;
  p.linear_kn = V(0.0);
  return p;
}

/// Kinematics of a sphere (A) touching a rigid body B that neither moves nor turns — a plane
/// wall — along B's outward normal `outward` (from B into A), with overlap δ: infinite radius and
/// mass on B's side.
template <class V>
[[gnu::always_inline]] CASCADE_HD inline ContactPoint<V> sphere_on_fixed(const V delta, const Lanes3<V> outward,
                                                              const Lanes3<V> vi, const Lanes3<V> wi, const V ri,
                                                              const V inv_mass_i, const V inv_inertia_i) {
  ContactPoint<V> p;
  p.delta = delta;
  p.n = {-outward.x, -outward.y, -outward.z};
  const Lanes3<V> a = cross(wi, p.n);
  p.v_rel = {-(vi.x + ri * a.x), -(vi.y + ri * a.y), -(vi.z + ri * a.z)};
  p.w_rel = wi;
  p.r_star = ri;
  p.m_star = V(1.0) / inv_mass_i;
  p.lever_a = ri;
  p.lever_b = V(0.0);
  p.inv_inertia_sum = inv_inertia_i;
  p.linear_kn = V(0.0);
  return p;
}

}  // namespace contact
