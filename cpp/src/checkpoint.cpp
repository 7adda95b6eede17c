#include "sensorplan/checkpoint.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

constexpr char kMagic[8] = {'S', 'P', 'N', 'S', 'G', 'A', '2', '\n'};
// Version 2 added the CRC-32 of the whole file in its last four bytes; version 1 had none.
constexpr std::uint32_t kVersion = 2;
constexpr std::uint32_t kEndMarker = 0x454e4421;  // "END!"

// zlib's CRC-32 (ISO-HDLC, as in gzip and PNG) of a whole buffer, in chunks its uInt length can hold.
std::uint32_t crc32_of(const char* p, size_t n) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  while (n > 0) {
    const auto chunk = static_cast<uInt>(std::min<size_t>(n, 1u << 30));
    crc = ::crc32(crc, reinterpret_cast<const Bytef*>(p), chunk);
    p += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

// The file is built in memory, then written in one go with its CRC-32 appended.
class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    bytes(&v, sizeof v);
  }
  void bytes(const void* p, size_t n) { buf_.append(static_cast<const char*>(p), n); }
  void str(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  template <typename M>
  void matrix(const M& m) {
    put<std::int64_t>(m.rows());
    put<std::int64_t>(m.cols());
    bytes(m.data(), sizeof(double) * static_cast<size_t>(m.size()));
  }
  const std::string& seal() {
    put(crc32_of(buf_.data(), buf_.size()));
    return buf_;
  }

 private:
  std::string buf_;
};

// Reads a whole file already in memory, never past its end.
class Reader {
 public:
  Reader(const std::string& buf, size_t end, std::string path) : buf_(buf), end_(end), path_(std::move(path)) {}
  template <typename T>
  T get() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  void bytes(void* p, size_t n) {
    if (n > end_ - pos_) SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is truncated");
    if (n > 0) std::memcpy(p, buf_.data() + pos_, n);
    pos_ += n;
  }
  std::string str() {
    std::string s(size(1 << 20), '\0');
    bytes(s.data(), s.size());
    return s;
  }
  template <typename M>
  void matrix(M& m, Eigen::Index rows, Eigen::Index cols) {
    if (get<std::int64_t>() != rows || get<std::int64_t>() != cols)
      SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is corrupt (array shape)");
    m.resize(rows, cols);
    bytes(m.data(), sizeof(double) * static_cast<size_t>(m.size()));
  }
  size_t size(std::uint64_t limit) {
    const auto n = get<std::uint64_t>();
    if (n > limit) SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is corrupt (a size)");
    return static_cast<size_t>(n);
  }
  bool at_end() const { return pos_ == end_; }

 private:
  const std::string& buf_;
  size_t end_;
  size_t pos_ = 0;
  std::string path_;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

std::string read_whole(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) SENSORPLAN_THROW(FileNotFound, "checkpoint ", path, " cannot be opened: ", std::strerror(errno));
  std::string buf;
  char chunk[1 << 16];
  size_t n = 0;
  while ((n = std::fread(chunk, 1, sizeof chunk, f.get())) > 0) buf.append(chunk, n);
  if (std::ferror(f.get())) SENSORPLAN_THROW(Error, "reading checkpoint ", path, " failed: ", std::strerror(errno));
  return buf;
}

}  // namespace

std::string checkpoint_fingerprint(const Problem& problem, const Nsga2Settings& settings) {
  std::string s = detail::concat("n_var=", problem.n_var(), " n_obj=", problem.n_obj(), " pop_size=", settings.pop_size,
                                 " lower=[");
  for (Eigen::Index i = 0; i < problem.lower().size(); ++i) s += detail::concat(i ? "," : "", problem.lower()[i]);
  s += "] upper=[";
  for (Eigen::Index i = 0; i < problem.upper().size(); ++i) s += detail::concat(i ? "," : "", problem.upper()[i]);
  s += "] periodic=";
  for (bool p : problem.periodic()) s += p ? '1' : '0';
  return s + " tag=" + settings.checkpoint_tag;
}

void write_checkpoint(const std::string& path, const std::string& fingerprint, int generation, long evaluations,
                      const std::array<std::uint64_t, 4>& random_state, const Population& parents,
                      const std::vector<GenerationRecord>& history) {
  const std::string tmp = detail::concat(path, ".tmp.", ::getpid());
  Writer w;
  w.bytes(kMagic, sizeof kMagic);
  w.put(kVersion);
  w.str(fingerprint);
  w.put<std::int64_t>(generation);
  w.put<std::int64_t>(evaluations);
  w.put(random_state);
  w.matrix(parents.X);
  w.matrix(parents.F);
  w.matrix(parents.violation);
  for (int r : parents.rank) w.put<std::int32_t>(r);
  w.bytes(parents.crowding.data(), sizeof(double) * parents.crowding.size());
  w.put<std::uint64_t>(history.size());
  for (const auto& h : history) {
    w.put<std::int64_t>(h.generation);
    w.put<std::int64_t>(h.evaluations);
    w.matrix(h.X);
    w.matrix(h.F);
    w.matrix(h.violation);
  }
  w.put(kEndMarker);
  const std::string& content = w.seal();
  {
    File f(std::fopen(tmp.c_str(), "wb"));
    if (!f) SENSORPLAN_THROW(FileNotFound, "cannot write checkpoint ", tmp, ": ", std::strerror(errno));
    const bool ok = std::fwrite(content.data(), 1, content.size(), f.get()) == content.size() &&
                    std::fflush(f.get()) == 0 && ::fsync(::fileno(f.get())) == 0;
    if (!ok) {
      const int err = errno;
      f.reset();
      std::remove(tmp.c_str());
      SENSORPLAN_THROW(Error, "writing checkpoint ", tmp, " failed: ", std::strerror(err));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    SENSORPLAN_THROW(Error, "cannot move checkpoint into place at ", path, ": ", std::strerror(errno));
  }
}

void read_checkpoint(const std::string& path, const std::string& fingerprint, Eigen::Index pop_size, Eigen::Index n_var,
                     Eigen::Index n_obj, int& generation, long& evaluations, std::array<std::uint64_t, 4>& random_state,
                     Population& parents, std::vector<GenerationRecord>& history) {
  const std::string buf = read_whole(path);
  // The magic and the version first, so that an older format is named as such; then the CRC-32 of
  // everything before its last four bytes, before any of the content is believed.
  if (buf.size() < sizeof kMagic + sizeof kVersion || std::memcmp(buf.data(), kMagic, sizeof kMagic) != 0)
    SENSORPLAN_THROW(ParseError, path, " is not a sensorplan NSGA-II checkpoint");
  std::uint32_t version = 0;
  std::memcpy(&version, buf.data() + sizeof kMagic, sizeof version);
  std::uint32_t stored = 0;
  if (version == 1 && buf.size() >= sizeof kMagic + sizeof version + sizeof stored &&
      std::memcmp(buf.data() + buf.size() - sizeof kEndMarker, &kEndMarker, sizeof kEndMarker) == 0)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path,
                     " has format version 1, written by an older sensorplan; this sensorplan reads version ", kVersion,
                     " only: run again without --resume");
  if (buf.size() < sizeof kMagic + sizeof kVersion + sizeof stored)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " is truncated");
  const size_t body = buf.size() - sizeof stored;
  std::memcpy(&stored, buf.data() + body, sizeof stored);
  if (crc32_of(buf.data(), body) != stored)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path,
                     " is corrupted: its CRC-32 does not match its content (truncated, or changed on disk)");
  if (version != kVersion)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " has format version ", version,
                     "; this sensorplan reads version ", kVersion);
  Reader r(buf, body, path);
  char magic[sizeof kMagic + sizeof kVersion];
  r.bytes(magic, sizeof magic);
  const std::string theirs = r.str();
  if (theirs != fingerprint)
    SENSORPLAN_THROW(InvalidArgument, "checkpoint ", path, " belongs to another run: it was written for\n  ", theirs,
                     "\nbut this run is\n  ", fingerprint);
  const Eigen::Index n = pop_size;
  const auto stored_generation = r.get<std::int64_t>();
  if (stored_generation < 0 || stored_generation > std::numeric_limits<int>::max())
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " is corrupt (the generation)");
  generation = static_cast<int>(stored_generation);
  evaluations = static_cast<long>(r.get<std::int64_t>());
  random_state = r.get<std::array<std::uint64_t, 4>>();
  r.matrix(parents.X, n, n_var);
  r.matrix(parents.F, n, n_obj);
  r.matrix(parents.violation, n, 1);
  parents.rank.resize(static_cast<size_t>(n));
  for (auto& rank : parents.rank) rank = r.get<std::int32_t>();
  parents.crowding.resize(static_cast<size_t>(n));
  r.bytes(parents.crowding.data(), sizeof(double) * parents.crowding.size());
  history.resize(r.size(static_cast<std::uint64_t>(generation) + 1));
  for (auto& h : history) {
    h.generation = static_cast<int>(r.get<std::int64_t>());
    h.evaluations = static_cast<long>(r.get<std::int64_t>());
    r.matrix(h.X, n, n_var);
    r.matrix(h.F, n, n_obj);
    r.matrix(h.violation, n, 1);
  }
  if (r.get<std::uint32_t>() != kEndMarker || !r.at_end())
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " is corrupt (no end marker)");
}

}  // namespace sensorplan
