#include "cascade/core/error.hpp"

namespace cascade {

Error input_error(std::string_view file, std::size_t line, std::string_view message) {
  std::string text;
  text.reserve(file.size() + message.size() + 24);
  text.append(file).append(":").append(std::to_string(line)).append(": ").append(message);
  return Error(text);
}

}  // namespace cascade
