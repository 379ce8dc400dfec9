#pragma once
/// \file Pair lists as CSV: a header `i,j`, then one pair per line.

#include <cstdint>
#include <ostream>
#include <span>
#include <string>

#include "cascade/grid/neighbor_pairs.hpp"

namespace cascade {

/// Writes `i,j` (header) and one line per pair, in the order given.
void write_pairs_csv(std::ostream& out, std::span<const IdPair> pairs);

/// Writes the pairs to a file; throws cascade::Error if the file cannot be written.
void write_pairs_csv(const std::string& path, std::span<const IdPair> pairs);

}  // namespace cascade
