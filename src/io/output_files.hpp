#pragma once
// Private to src/io: the file plumbing every writer of run output shares — VTK XML arrays,
// CSV files that resume, and the checkpoint container (magic, version, body, trailer).

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <utility>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string_view>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/vortex.hpp"
#include "cascade/models/particle_set.hpp"
#include "vtk_xml.hpp"

namespace cascade::io_detail {

/// DIR/pieces, where the processes' pieces of a frame go; cascade::Error naming it if it cannot be made.
inline void make_pieces_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/pieces", ec);
  if (ec) throw Error(dir + "/pieces: cannot create the folder of the frames' pieces (" + ec.message() + ")");
}

/// The centres of the particles a process holds (owned and ghosts, in any order), by id.
class CentresById {
 public:
  explicit CentresById(const Particles& p) : p_(p), slot_(p.size()) {
    for (std::size_t i = 0; i < p.size(); ++i) slot_[i] = {p.id[i], i};
    std::sort(slot_.begin(), slot_.end());
  }
  [[nodiscard]] std::optional<Vec3> operator()(std::uint32_t id) const {
    const auto it = std::lower_bound(slot_.begin(), slot_.end(), std::pair{id, std::size_t{0}});
    if (it == slot_.end() || it->first != id) return std::nullopt;
    return Vec3{p_.x[it->second], p_.y[it->second], p_.z[it->second]};
  }

 private:
  const Particles& p_;
  std::vector<std::pair<std::uint32_t, std::size_t>> slot_;  // (id, slot), by id
};

inline std::string frame_name(std::uint64_t step, const char* prefix = "particles") {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s_%06" PRIu64 ".vtp", prefix, step);
  return buf;
}

/// One data array of a frame: what it holds, its name and components (what a .pvtp declares).
struct FrameArray {
  VtkValues values;
  const char* name;
  int components;
};

/// DIR/NAME, a VTK parallel PolyData index: positions, `arrays` as point data
/// (`section` "PPointData") or cell data ("PCellData", with its Scalars/Vectors attributes), and
/// the pieces `sources` (names relative to DIR), written whole; the types those of `format`.
template <class Arrays, class Sources>
void write_pvtp_index(const std::string& path, const char* section, const char* attributes, const Arrays& arrays,
                      const Sources& sources, VtkFormat format) {
  AtomicFile file(path);
  std::FILE* f = file.get();
  std::fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "  <PPolyData GhostLevel=\"0\">\n    <PPoints>\n"
             "      <PDataArray type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\"/>\n    </PPoints>\n", f);
  std::fprintf(f, "    <%s %s>\n", section, attributes);
  for (const FrameArray& a : arrays)
    std::fprintf(f, "      <PDataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"/>\n", vtk_type(a.values, format),
                 a.name, a.components);
  std::fprintf(f, "    </%s>\n", section);
  for (const std::string& source : sources) std::fprintf(f, "    <Piece Source=\"%s\"/>\n", source.c_str());
  std::fputs("  </PPolyData>\n</VTKFile>\n", f);
  file.commit();
}

// Opens a CSV for writing: a fresh file with its header, or (resuming) the existing one to
// append to.
inline void open_csv(std::ofstream& out, const std::string& path, const char* header, bool append) {
  const bool fresh = !append || !std::filesystem::exists(path);
  out.open(path, fresh ? std::ios::trunc : std::ios::app);
  if (!out) throw Error(path + ": cannot open for writing");
  if (fresh) out << header << '\n';
}

// Keeps the header and the rows of a CSV whose first column (the step) is at most `step`; a
// last line without its newline (a crash mid-write) goes too. Rewritten only if a row goes.
inline void trim_csv_after(const std::string& path, std::uint64_t step) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::string kept;
  std::size_t pos = 0;
  bool header = true, dropped = false;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) {  // cut short
      dropped = true;
      break;
    }
    const std::string_view line(text.data() + pos, end + 1 - pos);
    if (header || std::strtoull(line.data(), nullptr, 10) <= step) kept.append(line);
    else dropped = true;
    header = false;
    pos = end + 1;
  }
  if (!dropped) return;
  AtomicFile out(path, true);
  std::fwrite(kept.data(), 1, kept.size(), out.get());
  out.commit();
}

// Checkpoints: magic, format version, then counts and raw little-endian arrays. Each kind of
// checkpoint (magic) counts its own versions; 1 is the first of every kind.
inline constexpr std::uint32_t kCheckpointVersion = 1;

class Writer {
 public:
  explicit Writer(std::FILE* f) : f_(f) {}
  void raw(const void* data, std::size_t bytes) {
    if (bytes > 0) std::fwrite(data, 1, bytes, f_);  // an empty array may have no storage at all
  }
  template <class T>
  void value(T v) { raw(&v, sizeof v); }
  template <class C>
  void array(const C& c) {
    value<std::uint64_t>(c.size());
    raw(c.data(), c.size() * sizeof(c[0]));
  }

 private:
  std::FILE* f_;
};

class Reader {
 public:
  /// `bytes`: the file's size; no array may claim more elements than the bytes left could hold
  /// (a count read from a damaged file must not size an allocation).
  Reader(std::FILE* f, std::string path, std::uint64_t bytes) : f_(f), path_(std::move(path)), left_(bytes) {}
  void raw(void* data, std::size_t bytes) {
    if (bytes > left_ || (bytes > 0 && std::fread(data, 1, bytes, f_) != bytes))
      throw Error(path_ + ": truncated checkpoint");
    left_ -= bytes;
  }
  template <class T>
  T value() {
    T v;
    raw(&v, sizeof v);
    return v;
  }
  /// An array of n elements, n read from the file and checked against `expected` (when given)
  /// and against the bytes left before anything is allocated.
  template <class C>
  void array(C& c, std::optional<std::uint64_t> expected = std::nullopt) {
    const auto n = value<std::uint64_t>();
    if (expected && n != *expected)
      throw Error(path_ + ": corrupt checkpoint (an array holds " + std::to_string(n) + " elements, " +
                  std::to_string(*expected) + " expected)");
    if (n > left_ / sizeof(c[0]))
      throw Error(path_ + ": truncated checkpoint (an array of " + std::to_string(n) + " elements, more than the file holds)");
    c.resize(n);
    raw(c.data(), n * sizeof(c[0]));
  }
  /// Bytes not read yet (a count of records checked against it before anything is sized).
  [[nodiscard]] std::uint64_t left() const { return left_; }

 private:
  std::FILE* f_;
  std::string path_;
  std::uint64_t left_;
};

/// DIR/checkpoint_NNNNNN.bin: magic, version, what `body` writes, the magic again as a trailer
/// (a cut-off file is recognised); written as an AtomicFile, so a crash mid-write leaves the
/// previous checkpoint intact.
inline std::string checkpoint_file_name(const std::string& dir, std::uint64_t step) {
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint_%06" PRIu64 ".bin", step);
  return dir + "/" + name;
}

/// The container at `path` (a checkpoint's piece: another name).
template <class Body>
void write_container(const std::string& path, const char (&magic)[12], Body&& body, std::uint32_t version) {
  AtomicFile file(path, true);
  Writer w(file.get());
  w.raw(magic, sizeof magic);
  w.value(version);
  body(w);
  w.raw(magic, sizeof magic);
  file.commit(true);  // the directory too: the checkpoint a resume needs must survive a power loss
}

template <class Body>
std::string write_checkpoint_file(const std::string& dir, std::uint64_t step, const char (&magic)[12], Body&& body,
                                  std::uint32_t version = kCheckpointVersion) {
  const std::string path = checkpoint_file_name(dir, step);
  write_container(path, magic, body, version);
  return path;
}

/// Opens a checkpoint, checks its magic and version (oldest..newest), lets `body` read the rest
/// (body(reader), or body(reader, version) where older versions are read too), checks the
/// trailer; errors name the file.
template <class Body>
auto read_checkpoint_file(const std::string& path, const char (&magic)[12], Body&& body,
                          std::uint32_t newest = kCheckpointVersion, std::uint32_t oldest = kCheckpointVersion) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path + ": cannot open the checkpoint");
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  std::error_code size_error;
  const std::uint64_t size = std::filesystem::file_size(path, size_error);
  if (size_error) throw Error(path + ": cannot read the checkpoint's size");
  Reader r(f, path, size);
  char got[12];
  if (size < sizeof got || (r.raw(got, sizeof got), std::memcmp(got, magic, sizeof got) != 0))
    throw Error(path + ": not a Cascade checkpoint of this kind of scene");
  const auto version = r.value<std::uint32_t>();
  if (version < oldest || version > newest)
    throw Error(path + ": checkpoint format version " + std::to_string(version) + ", this Cascade reads version" +
                (oldest == newest ? " " + std::to_string(newest)
                                  : "s " + std::to_string(oldest) + " to " + std::to_string(newest)));
  auto result = [&] {
    if constexpr (std::is_invocable_v<Body, Reader&, std::uint32_t>)
      return body(r, version);
    else
      return body(r);
  }();
  r.raw(got, sizeof got);
  if (std::memcmp(got, magic, sizeof got) != 0) throw Error(path + ": corrupt checkpoint (bad trailer)");
  return result;
}

/// A particle model's state (the SPH and spring-mass checkpoints, a world's fluid section):
/// step, time, the particles' arrays and the positions of the last list build; model_output.cpp.
void put_model_state(Writer& w, const models::ModelState& st);
[[nodiscard]] models::ModelState get_model_state(Reader& r, std::size_t particles, const std::string& path);
/// Fire's state (the fire checkpoint, a world's fire section, a vortex run's passive particles).
void write_fire_state(Writer& w, const models::FireSystem::State& st);
[[nodiscard]] models::FireSystem::State read_fire_state(Reader& r, std::size_t emitters);
/// The vortons' state, with their passive particles (the vortex checkpoint, a world's section).
void write_vortex_state(Writer& w, const models::VortexSystem::State& st);
[[nodiscard]] models::VortexSystem::State read_vortex_state(Reader& r, std::size_t vortons, std::size_t emitters,
                                                            const std::string& path);

}  // namespace cascade::io_detail
