// A task run in a child process (fork + pipe), so that a library that aborts, overflows its heap or
// dies of a signal on a damaged input (assimp's parsers: benchmarks/fuzz_campaign.py) takes down the
// child, not the interpreter. The child runs the task, writes its bytes (or the message of what it
// threw) into a pipe and leaves with _exit; the parent reads them and reaps the child.
//
// Only the thread that forks exists in the child: the task must not wait for other threads or use
// OpenMP. glibc's malloc is safe after fork; the task may allocate and throw.
#pragma once

#include <functional>
#include <string>

namespace sensorplan::detail {

struct ChildOutcome {
  enum class Status {
    Ok,     // the task returned; `text` is its bytes
    Threw,  // the task threw; `text` is the message, `kind` its class
    Died,   // the child died (a signal, an exit of its own) or could not report; `text` says how
  };
  Status status = Status::Died;
  // For Threw: 'P' ParseError, 'I' InvalidArgument, 'F' FileNotFound, 'M' out of memory, 'X' any
  // other exception.
  char kind = 'X';
  std::string text;
};

// Runs `task` in a child process and returns what came of it; the last `stderr_tail` bytes the child
// wrote to stderr (an assertion's message) end a Died text. Where no child can be started (no fork
// on the platform, or fork fails), the task runs here, its exception caught the same way.
ChildOutcome run_in_child(const std::function<std::string()>& task, std::size_t stderr_tail = 600);

}  // namespace sensorplan::detail
