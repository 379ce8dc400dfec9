#include "narrowphase_bench.hpp"

#include "cascade/core/simd_targets.hpp"

#include <cmath>
#include <cstdio>

#include "cascade/core/error.hpp"
#include "cascade/io/triangle_pairs_csv.hpp"
#include "cascade/narrowphase/triangle_distance.hpp"
#include "flop_count.hpp"
#include "timing.hpp"
#include "triangle_pairs.hpp"

#if CASCADE_HAVE_FCL
#include <fcl/narrowphase/detail/primitive_shape_algorithm/triangle_distance.h>
#endif

namespace cascade::bench {

using namespace narrowphase;

FlopModel count_flops(int penalty_iterations) {
  kernel::Tri<Counted> a, b;
  const double va[9] = {0, 0, 0, 1, 0.1, 0, 0.2, 1, 0.1}, vb[9] = {0.3, 0.2, 0.5, 1, 0.4, 0.9, 0.1, 0.8, 0.7};
  for (int k = 0; k < 3; ++k) {
    a.v[k] = {va[3 * k], va[3 * k + 1], va[3 * k + 2]};
    b.v[k] = {vb[3 * k], vb[3 * k + 1], vb[3 * k + 2]};
  }
  FlopModel m;
  Counted::flops = 0;
  (void)kernel::exact(a, b);
  m.exact = Counted::flops + 1;  // + the square root the drivers take of d²
  PenaltyParameters prm;
  prm.iterations = penalty_iterations;
  Counted::flops = 0;
  (void)kernel::penalty(a, b, prm);
  m.penalty = Counted::flops + 1;
  return m;
}

namespace {

PairKind parse_kind(const std::string& k) {
  const char* names[] = {"random", "near-parallel", "touching", "intersecting", "degenerate", "particles"};
  for (int i = 0; i < 6; ++i)
    if (k == names[i]) return static_cast<PairKind>(i);
  throw Error("cascade bench narrowphase: unknown --kind '" + k + "'");
}

#if CASCADE_HAVE_FCL
/// FCL's input, converted before the clock starts: FCL's own layout, six vertices a pair.
struct FclPair {
  fcl::Vector3d P[3], Q[3];
};

std::vector<FclPair> to_fcl(const TriangleSoA& a, const TriangleSoA& b) {
  std::vector<FclPair> v(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Triangle ta = a.get(i), tb = b.get(i);
    for (int k = 0; k < 3; ++k) {
      v[i].P[k] = {ta.v[k][0], ta.v[k][1], ta.v[k][2]};
      v[i].Q[k] = {tb.v[k][0], tb.v[k][1], tb.v[k][2]};
    }
  }
  return v;
}

double fcl_distances(const std::vector<FclPair>& pairs, std::vector<double>& d) {
  d.resize(pairs.size());
  return seconds_of([&] {
    fcl::Vector3d p, q;
    for (std::size_t i = 0; i < pairs.size(); ++i)
      d[i] = fcl::detail::TriangleDistance<double>::triDistance(pairs[i].P, pairs[i].Q, p, q);
  });
}
#endif

}  // namespace

NarrowphaseBenchResult run_narrowphase_bench(const NarrowphaseBenchOptions& o) {
  NarrowphaseBenchResult r;
  TriangleSoA a, b;
  double scale = o.scale;
  if (!o.pairs_file.empty()) {
    TrianglePairSet set = read_triangle_pairs_csv(o.pairs_file);
    a = std::move(set.a);
    b = std::move(set.b);
    r.source = o.pairs_file;
    scale = 1.0;  // ε is absolute for a user's file
  } else {
    TrianglePairs p = make_triangle_pairs(parse_kind(o.kind), o.n, o.scale, o.seed);
    a = std::move(p.a);
    b = std::move(p.b);
    r.source = o.kind;
  }
  r.pairs = a.size();
  r.epsilon = o.epsilon * scale;
  r.simd_lanes = simd::active_target() == simd::Target::avx512 ? 8u : 4u;  // the batches' lanes (AVX2 and scalar: 4)

  std::vector<Method> methods;
  if (o.method == "all") methods = {Method::kExact, Method::kPenalty, Method::kHybridPair, Method::kHybridBatch};
  else if (auto m = parse_method(o.method)) methods = {*m};
  else throw Error("cascade bench narrowphase: unknown --method '" + o.method + "'");
  std::vector<bool> simds;
  if (o.simd == "both") simds = {false, true};
  else if (o.simd == "on") simds = {true};
  else if (o.simd == "off") simds = {false};
  else throw Error("cascade bench narrowphase: --simd must be on, off or both, not '" + o.simd + "'");

  DistanceSoA exact;
  pair_distances(a, b, exact, {Method::kExact, true, {}});
  for (std::size_t i = 0; i < r.pairs; ++i) r.contacts += exact.distance[i] < r.epsilon;

  const FlopModel flops = count_flops(o.penalty_iterations);
  DistanceSoA out;
  bool dumped = false;
  for (Method m : methods) {
    for (bool simd : simds) {
      BatchOptions bo{m, simd, {}};
      bo.penalty.iterations = o.penalty_iterations;
      bo.batch_threshold = o.batch_threshold;
      MethodResult mr;
      mr.method = std::string(to_string(m));
      mr.simd = simd;
      std::vector<double> t;
      BatchStats stats;
      for (int rep = 0; rep < o.repeat; ++rep) t.push_back(seconds_of([&] { stats = pair_distances(a, b, out, bo); }));
      mr.seconds = median(t);
      mr.pairs_per_s = double(r.pairs) / mr.seconds;
      mr.penalty_failures = stats.penalty_failures;
      mr.recomputed = stats.recomputed;
      const double total = m == Method::kExact
                               ? double(flops.exact) * double(r.pairs)
                               : double(flops.penalty) * double(r.pairs) + double(flops.exact) * double(stats.recomputed);
      mr.flops_per_pair = total / double(r.pairs);
      mr.mflops = total / mr.seconds / 1e6;
      std::size_t missed = 0;
      for (std::size_t i = 0; i < r.pairs; ++i) {
        missed += exact.distance[i] < r.epsilon && !(out.distance[i] < r.epsilon);
        const double e = std::abs(out.distance[i] - exact.distance[i]);
        mr.max_abs_error = std::max(mr.max_abs_error, std::isnan(e) ? INFINITY : e);
      }
      mr.miss_rate = r.contacts ? double(missed) / double(r.contacts) : 0.0;
      r.methods.push_back(mr);
      if (!dumped && !o.dump_file.empty()) {
        write_distances_csv(o.dump_file, out, r.pairs);
        dumped = true;
      }
    }
  }

#if CASCADE_HAVE_FCL
  r.have_fcl = true;
  std::vector<double> fd, t;
  const std::vector<FclPair> fcl_pairs = to_fcl(a, b);
  for (int rep = 0; rep < o.repeat; ++rep) t.push_back(fcl_distances(fcl_pairs, fd));
  r.fcl_seconds = median(t);
  r.fcl_pairs_per_s = double(r.pairs) / r.fcl_seconds;
  for (std::size_t i = 0; i < r.pairs; ++i)
    r.fcl_max_abs_error = std::max(r.fcl_max_abs_error, std::abs(fd[i] - exact.distance[i]));
#endif
  return r;
}

std::string to_json(const NarrowphaseBenchResult& r) {
  std::string s;
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "{\"pairs\": %zu, \"source\": \"%s\", \"epsilon\": %.6g, \"contacts\": %zu, \"simd_lanes\": %u, ",
                r.pairs, r.source.c_str(), r.epsilon, r.contacts, r.simd_lanes);
  s += buf;
  if (r.have_fcl) {
    std::snprintf(buf, sizeof buf, "\"fcl_pairs_per_s\": %.6g, \"fcl_seconds\": %.6g, \"fcl_max_abs_error\": %.3g, ",
                  r.fcl_pairs_per_s, r.fcl_seconds, r.fcl_max_abs_error);
    s += buf;
  } else {
    s += "\"fcl_pairs_per_s\": null, ";
  }
  s += "\"methods\": [";
  for (std::size_t i = 0; i < r.methods.size(); ++i) {
    const MethodResult& m = r.methods[i];
    std::snprintf(buf, sizeof buf,
                  "%s{\"method\": \"%s\", \"simd\": %s, \"seconds\": %.6g, \"pairs_per_s\": %.6g, \"mflops\": %.6g, "
                  "\"flops_per_pair\": %.1f, \"miss_rate\": %.6g, \"max_abs_error\": %.3g, \"penalty_failures\": %zu, "
                  "\"recomputed\": %zu}",
                  i ? ", " : "", m.method.c_str(), m.simd ? "true" : "false", m.seconds, m.pairs_per_s, m.mflops,
                  m.flops_per_pair, m.miss_rate, m.max_abs_error, m.penalty_failures, m.recomputed);
    s += buf;
  }
  return s + "]}";
}

std::string to_text(const NarrowphaseBenchResult& r) {
  std::string s;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "narrowphase benchmark: %zu triangle pairs (%s), one core, SIMD %u lanes; contact below eps = %.3g: "
                "%zu pairs\n%-13s %-5s %10s %12s %10s %9s %10s %10s %10s\n",
                r.pairs, r.source.c_str(), r.simd_lanes, r.epsilon, r.contacts, "method", "simd", "seconds",
                "pairs/s", "MFLOP/s", "flop/pair", "miss rate", "max error", "recomputed");
  s += buf;
  for (const MethodResult& m : r.methods) {
    std::snprintf(buf, sizeof buf, "%-13s %-5s %10.4f %12.4g %10.0f %9.0f %10.3g %10.3g %10zu\n", m.method.c_str(),
                  m.simd ? "on" : "off", m.seconds, m.pairs_per_s, m.mflops, m.flops_per_pair, m.miss_rate,
                  m.max_abs_error, m.recomputed);
    s += buf;
  }
  if (r.have_fcl) {
    std::snprintf(buf, sizeof buf, "%-13s %-5s %10.4f %12.4g   (max |FCL - exact| = %.3g)\n", "fcl", "off",
                  r.fcl_seconds, r.fcl_pairs_per_s, r.fcl_max_abs_error);
    s += buf;
  } else {
    s += "fcl: not built (libfcl-dev missing)\n";
  }
  return s;
}

}  // namespace cascade::bench
