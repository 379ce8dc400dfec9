#pragma once
/// \file Errors meant for the user: each says what went wrong and where.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cascade {

/// An error caused by the user's input or request; its message is complete and printable.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An error every process of a run throws at the same step (found by a collective check: a
/// particle out of the domain or blown up). Before the run ends, every process can then say
/// why: none is cut short by another's exit.
class CollectiveError : public Error {
 public:
  using Error::Error;
};

/// An error located in an input file: the message reads "FILE:LINE: MESSAGE".
[[nodiscard]] Error input_error(std::string_view file, std::size_t line, std::string_view message);

}  // namespace cascade
