// The error hierarchy of sensorplan. C++ code throws these; the bindings map each to the Python
// exception a user expects (see cpp/bindings/errors.cpp). The message is for the user: it names the
// file, the element and the reason. The C++ source location is kept apart, for debugging.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace sensorplan {

class Error : public std::runtime_error {
 public:
  Error(const std::string& message, const char* source_file = "", int source_line = 0)
      : std::runtime_error(message), source_file_(source_file), source_line_(source_line) {}
  const char* source_file() const noexcept { return source_file_; }
  int source_line() const noexcept { return source_line_; }

 private:
  const char* source_file_;
  int source_line_;
};

// A bad argument or value: wrong shape, NaN, out of range, inconsistent options.  -> ValueError
class InvalidArgument : public Error {
  using Error::Error;
};

// A file that does not exist or cannot be read.  -> FileNotFoundError
class FileNotFound : public Error {
  using Error::Error;
};

// A file that exists but whose content is malformed (URDF, mesh, features).  -> ValueError
class ParseError : public Error {
  using Error::Error;
};

namespace detail {
template <typename... Parts>
std::string concat(const Parts&... parts) {
  std::ostringstream out;
  out.precision(17);
  (out << ... << parts);
  return out.str();
}
}  // namespace detail

}  // namespace sensorplan

// SENSORPLAN_THROW(InvalidArgument, "radius must be > 0, got ", r);
#define SENSORPLAN_THROW(Type, ...) \
  throw ::sensorplan::Type(::sensorplan::detail::concat(__VA_ARGS__), __FILE__, __LINE__)
