#include "detail/child_process.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <new>
#include <utility>

#include "sensorplan/errors.hpp"

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#define SENSORPLAN_HAVE_FORK 1
#endif

namespace sensorplan::detail {

namespace {

ChildOutcome run_here(const std::function<std::string()>& task) {
  ChildOutcome out;
  out.status = ChildOutcome::Status::Threw;
  try {
    out.text = task();
    out.status = ChildOutcome::Status::Ok;
  } catch (const ParseError& e) {
    out.kind = 'P';
    out.text = e.what();
  } catch (const InvalidArgument& e) {
    out.kind = 'I';
    out.text = e.what();
  } catch (const FileNotFound& e) {
    out.kind = 'F';
    out.text = e.what();
  } catch (const std::bad_alloc&) {
    out.kind = 'M';
    out.text = "out of memory";
  } catch (const std::exception& e) {
    out.kind = 'X';
    out.text = e.what();
  } catch (...) {
    out.kind = 'X';
    out.text = "an exception that is not a std::exception";
  }
  return out;
}

#ifdef SENSORPLAN_HAVE_FORK

// The child's report: status ('O' or 'E'), kind, the length of the text (8 bytes), the text.
constexpr std::size_t kHeader = 10;

bool write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool make_pipe(int fds[2]) {
  if (::pipe(fds) != 0) return false;
  ::fcntl(fds[0], F_SETFD, FD_CLOEXEC);
  ::fcntl(fds[1], F_SETFD, FD_CLOEXEC);
  return true;
}

[[noreturn]] void child(const std::function<std::string()>& task, int out, int err) {
  // Die of what kills us: a handler inherited from the parent (Python's faulthandler) would report
  // the parent's state; Ctrl-C must stop a reader that hangs.
  for (const int sig : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGINT}) std::signal(sig, SIG_DFL);
  ::dup2(err, 2);
  const ChildOutcome o = run_here(task);
  std::string report(kHeader, '\0');
  report[0] = o.status == ChildOutcome::Status::Ok ? 'O' : 'E';
  report[1] = o.kind;
  const std::uint64_t n = o.text.size();
  std::memcpy(&report[2], &n, sizeof n);
  const bool sent = write_all(out, report.data(), report.size()) && write_all(out, o.text.data(), o.text.size());
  ::_exit(sent ? 0 : 3);
}

std::string describe(int status, bool reaped) {
  if (!reaped) return "it ended without a report";
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::strsignal(sig);
    return concat("killed by signal ", sig, name != nullptr ? concat(" (", name, ")") : std::string());
  }
  if (WIFEXITED(status)) return concat("it exited with status ", WEXITSTATUS(status), " without a report");
  return "it ended without a report";
}

std::string tail_of(const std::string& text, std::size_t n) {
  std::string t = text.size() > n ? "..." + text.substr(text.size() - n) : text;
  for (char& c : t)
    if (c == '\n' || c == '\r') c = ' ';
  while (!t.empty() && t.back() == ' ') t.pop_back();
  return t;
}

#endif

}  // namespace

ChildOutcome run_in_child(const std::function<std::string()>& task, std::size_t stderr_tail) {
#ifndef SENSORPLAN_HAVE_FORK
  (void)stderr_tail;
  return run_here(task);
#else
  int out[2], err[2];
  if (!make_pipe(out)) return run_here(task);
  if (!make_pipe(err)) {
    ::close(out[0]);
    ::close(out[1]);
    return run_here(task);
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(out[0]);
    ::close(err[0]);
    child(task, out[1], err[1]);
  }
  ::close(out[1]);
  ::close(err[1]);
  if (pid < 0) {
    ::close(out[0]);
    ::close(err[0]);
    return run_here(task);
  }
  // Both pipes read to their end at once: a child that writes much to stderr must not block.
  std::string report, errors;
  const std::size_t keep = std::max<std::size_t>(stderr_tail, 1u << 16);
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open_fds = 2;
  char buf[1 << 16];
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (pollfd& p : fds) {
      if (p.fd < 0 || p.revents == 0) continue;
      const ssize_t n = ::read(p.fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ::close(p.fd);
        p.fd = -1;
        --open_fds;
        continue;
      }
      std::string& into = p.fd == out[0] ? report : errors;
      into.append(buf, static_cast<std::size_t>(n));
      if (&into == &errors && errors.size() > 2 * keep) errors.erase(0, errors.size() - keep);
    }
  }
  for (const pollfd& p : fds)
    if (p.fd >= 0) ::close(p.fd);
  int status = 0;
  pid_t reaped = -1;
  do reaped = ::waitpid(pid, &status, 0);
  while (reaped < 0 && errno == EINTR);

  ChildOutcome o;
  std::uint64_t n = 0;
  if (report.size() >= kHeader) std::memcpy(&n, &report[2], sizeof n);
  const bool complete = report.size() >= kHeader && report.size() - kHeader == n &&
                        (report[0] == 'O' || report[0] == 'E') &&
                        (reaped != pid || (WIFEXITED(status) && WEXITSTATUS(status) == 0));
  if (!complete) {
    o.status = ChildOutcome::Status::Died;
    o.text = describe(status, reaped == pid);
    const std::string said = tail_of(errors, stderr_tail);
    if (!said.empty()) o.text += ": " + said;
    return o;
  }
  // What the child wrote to stderr and lived (a library's warnings) is passed on, as in one process.
  if (!errors.empty()) write_all(2, errors.data(), errors.size());
  o.status = report[0] == 'O' ? ChildOutcome::Status::Ok : ChildOutcome::Status::Threw;
  o.kind = report[1];
  report.erase(0, kHeader);
  o.text = std::move(report);
  return o;
#endif
}

}  // namespace sensorplan::detail
