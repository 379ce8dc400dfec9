#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "cascade/io/pairs_csv.hpp"
#include "cascade/io/points_csv.hpp"
#include "commands.hpp"

namespace cascade::app {

namespace {
struct NeighborsOptions {
  std::string points;
  std::optional<double> radius;
  double margin = 0.0;
  std::optional<double> periodic;
  std::string out;
  std::string method = "uniform";
  int threads = 0;
};

int run_neighbors(const NeighborsOptions& o) {
  if (o.threads > 0) set_thread_count(o.threads);
  const PointSet points = read_points_csv(o.points);
  NeighborQuery query;
  query.margin = o.margin;
  query.periodic_length = o.periodic;
  query.method = o.method == "multilevel" ? BroadPhase::kMultilevel : BroadPhase::kUniform;
  if (points.has_radius()) {
    if (o.radius)
      throw Error(o.points + ": the file has an r column, so pairs are found within r_i + r_j + "
                             "margin; drop --radius");
  } else {
    if (!o.radius)
      throw Error(o.points + ": no r column in the file: give the search distance with --radius R");
    query.radius = *o.radius;
  }
  const auto pairs = neighbor_pairs(points.x, points.y, points.z, points.r, query);
  if (o.out.empty()) {
    std::ios::sync_with_stdio(false);
    write_pairs_csv(std::cout, pairs);
    std::cout.flush();
    if (!std::cout) throw Error("cannot write the pairs to standard output");
  } else {
    write_pairs_csv(o.out, pairs);
    std::fprintf(stderr, "cascade neighbors: %zu points, %zu pairs written to %s\n",
                 points.size(), pairs.size(), o.out.c_str());
  }
  return 0;
}
}  // namespace

void add_neighbors_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<NeighborsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "neighbors",
      "Write every pair of points within a distance (i < j, sorted) as CSV lines 'i,j'.\n"
      "POINTS.csv has the header x,y,z (give --radius) or x,y,z,r (pairs within r_i+r_j+margin).");
  cmd->add_option("points", o->points, "CSV file of points")->required();
  cmd->add_option("--radius", o->radius, "search distance R for points without radii (pairs within R + margin)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--margin", o->margin, "added to the search distance (default 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--periodic", o->periodic, "periodic cube [0, L)^3 with minimum-image distances")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "output file (default: standard output)");
  cmd->add_option("--method", o->method,
                  "broad phase: uniform (one grid) or multilevel (a grid per size class, for very "
                  "different radii); default uniform")
      ->check(CLI::IsMember({"uniform", "multilevel"}));
  cmd->add_option("--threads", o->threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  cmd->callback([o, &action] { action = [o] { return run_neighbors(*o); }; });
}

}  // namespace cascade::app
