#pragma once
// The kinds of scene a Simulation runs (simulation.cpp lists them in the order they are asked).
// Internal to src/run; a new kind is one file defining its SimulationKind, named here.
#include "cascade/run/simulation.hpp"

namespace cascade::run_detail {

extern const SimulationKind kVortexKind, kFireKind, kSphKind, kSpringMassKind;  // model_runs.cpp
extern const SimulationKind kWorldKind;   // world_run.cpp: spheres with mesh bodies or mesh walls
extern const SimulationKind kMeshKind;    // mesh_run.cpp: mesh particles alone
extern const SimulationKind kSphereKind;  // sphere_run.cpp: spheres alone, on any process count

}  // namespace cascade::run_detail
