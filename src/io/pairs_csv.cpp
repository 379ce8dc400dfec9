#include "cascade/io/pairs_csv.hpp"

#include <charconv>
#include <fstream>
#include <string>

#include "cascade/core/error.hpp"

namespace cascade {

void write_pairs_csv(std::ostream& out, std::span<const IdPair> pairs) {
  // Formats in large blocks: millions of pairs are written in well under a second.
  constexpr std::size_t kBlock = 1 << 16;
  std::string buffer;
  buffer.reserve(kBlock + 32);
  buffer = "i,j\n";
  char number[16];
  for (const IdPair& p : pairs) {
    auto r = std::to_chars(number, number + sizeof number, p.first);
    buffer.append(number, r.ptr);
    buffer.push_back(',');
    r = std::to_chars(number, number + sizeof number, p.second);
    buffer.append(number, r.ptr);
    buffer.push_back('\n');
    if (buffer.size() >= kBlock) {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    }
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

void write_pairs_csv(const std::string& path, std::span<const IdPair> pairs) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path + ": cannot open file for writing");
  write_pairs_csv(out, pairs);
  out.flush();
  if (!out) throw Error(path + ": write error");
}

}  // namespace cascade
