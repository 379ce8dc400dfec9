#pragma once
/// \file The sphere contact law, written once as small evaluators over a lane type V: `double`
/// (one contact; also what `#pragma omp simd` loops vectorise) or `simd::Vec` (kLanes contacts
/// at once). Branches are selects that keep the untaken side's value, and only operations that
/// round as their scalar twins do are used (simd.hpp), so every instantiation gives the same
/// bits (tests/dem/test_contact_model.cpp). The sub-models follow LAMMPS GRANULAR's split:
///
///   normal (Hertz | Linear: elastic force, stiffnesses, damping coefficients)
///   + viscoelastic normal force (dashpot, no attraction)
///   + tangential (Mindlin spring with history, the Coulomb cone; docs/dem.md)
///   + rolling (constant directional torque, limited per step; in `evaluate`)
///   + adhesion: JKR (replaces Hertz's elastic force, with hysteresis), SJKR, liquid bridges
///
/// `evaluate` composes them for one contact point given its kinematics (ContactPoint); the
/// callers (sphere pairs, plane walls, sphere–mesh-body and mesh body–body contacts, in scalar
/// loops or batches)
/// only build the kinematics and scatter the result. A new normal model is a struct with
/// `stiffness()`; docs/architecture.md "A new contact law" has the recipe.

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "cascade/core/simd.hpp"
#include "cascade/dem/contact_law.hpp"

namespace cascade {
#include "cascade/dem/contact_model.inl"
}  // namespace cascade
