#include "sensorplan/checkpoint.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

constexpr char kMagic[8] = {'S', 'P', 'N', 'S', 'G', 'A', '2', '\n'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kEndMarker = 0x454e4421;  // "END!"

class Writer {
 public:
  explicit Writer(std::FILE* f) : f_(f) {}
  template <typename T>
  void put(const T& v) {
    bytes(&v, sizeof v);
  }
  void bytes(const void* p, size_t n) {
    if (n > 0 && std::fwrite(p, 1, n, f_) != n) ok_ = false;
  }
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
  bool ok() const { return ok_; }

 private:
  std::FILE* f_;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  template <typename T>
  T get() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  void bytes(void* p, size_t n) {
    if (n > 0 && std::fread(p, 1, n, f_) != n) SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is truncated");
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

 private:
  std::FILE* f_;
  std::string path_;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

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
  {
    File f(std::fopen(tmp.c_str(), "wb"));
    if (!f) SENSORPLAN_THROW(FileNotFound, "cannot write checkpoint ", tmp, ": ", std::strerror(errno));
    Writer w(f.get());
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
    const bool ok = w.ok() && std::fflush(f.get()) == 0 && ::fsync(::fileno(f.get())) == 0;
    if (!ok) {
      std::remove(tmp.c_str());
      SENSORPLAN_THROW(Error, "writing checkpoint ", tmp, " failed: ", std::strerror(errno));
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
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) SENSORPLAN_THROW(FileNotFound, "checkpoint ", path, " cannot be opened: ", std::strerror(errno));
  Reader r(f.get(), path);
  char magic[sizeof kMagic];
  r.bytes(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    SENSORPLAN_THROW(ParseError, path, " is not a sensorplan NSGA-II checkpoint");
  const auto version = r.get<std::uint32_t>();
  if (version != kVersion)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " has format version ", version,
                     "; this sensorplan reads version ", kVersion);
  const std::string theirs = r.str();
  if (theirs != fingerprint)
    SENSORPLAN_THROW(InvalidArgument, "checkpoint ", path, " belongs to another run: it was written for\n  ", theirs,
                     "\nbut this run is\n  ", fingerprint);
  const Eigen::Index n = pop_size;
  generation = static_cast<int>(r.get<std::int64_t>());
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
  if (r.get<std::uint32_t>() != kEndMarker)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " is corrupt (no end marker)");
}

}  // namespace sensorplan
