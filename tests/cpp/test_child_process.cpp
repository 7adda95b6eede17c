// A task run in a child process: its bytes, its exceptions and its death come back to the parent,
// which lives on.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <stdexcept>
#include <string>

#include "../../cpp/src/detail/child_process.hpp"
#include "sensorplan/errors.hpp"

namespace sp = sensorplan;
using sp::detail::ChildOutcome;
using sp::detail::run_in_child;

namespace {
int g_counter = 0;
}

TEST(ChildProcess, ReturnsTheTasksBytesFromAnotherProcess) {
  const std::string parent = std::to_string(::getpid());
  g_counter = 1;
  const ChildOutcome o = run_in_child([] {
    g_counter = 99;  // the child's copy of memory
    return std::to_string(::getpid());
  });
  ASSERT_EQ(o.status, ChildOutcome::Status::Ok) << o.text;
  EXPECT_NE(o.text, parent);
  EXPECT_GT(std::stol(o.text), 0);
  EXPECT_EQ(g_counter, 1);
}

TEST(ChildProcess, PassesManyMegabytesThroughThePipeUnchanged) {
  // Far more than a pipe's buffer: the parent must read while the child writes.
  const auto make = [] {
    std::string s(12u << 20, '\0');
    unsigned x = 12345;
    for (char& c : s) c = static_cast<char>((x = x * 1103515245u + 12345u) >> 24);
    return s;
  };
  const ChildOutcome o = run_in_child(make);
  ASSERT_EQ(o.status, ChildOutcome::Status::Ok);
  EXPECT_EQ(o.text.size(), 12u << 20);
  EXPECT_TRUE(o.text == make());
  const ChildOutcome empty = run_in_child([] { return std::string(); });
  EXPECT_EQ(empty.status, ChildOutcome::Status::Ok);
  EXPECT_EQ(empty.text, "");
}

TEST(ChildProcess, AnExceptionComesBackWithItsClassAndMessage) {
  const auto threw = [](const std::function<std::string()>& task, char kind, const std::string& text) {
    const ChildOutcome o = run_in_child(task);
    EXPECT_EQ(o.status, ChildOutcome::Status::Threw);
    EXPECT_EQ(o.kind, kind);
    EXPECT_EQ(o.text, text);
  };
  threw([]() -> std::string { SENSORPLAN_THROW(ParseError, "a.ply: bad ", 3); }, 'P', "a.ply: bad 3");
  threw([]() -> std::string { SENSORPLAN_THROW(InvalidArgument, "x < 0"); }, 'I', "x < 0");
  threw([]() -> std::string { SENSORPLAN_THROW(FileNotFound, "no b.stl"); }, 'F', "no b.stl");
  threw([]() -> std::string { throw std::bad_alloc(); }, 'M', "out of memory");
  threw([]() -> std::string { throw std::runtime_error("other"); }, 'X', "other");
  threw([]() -> std::string { throw 42; }, 'X', "an exception that is not a std::exception");
}

TEST(ChildProcess, AChildThatAbortsOrSegfaultsIsReportedAndTheParentLivesOn) {
  const ChildOutcome aborted = run_in_child([]() -> std::string {
    std::fputs("ai_assert failure in Parser.cpp(12): a == b\n", stderr);
    std::abort();
  });
  EXPECT_EQ(aborted.status, ChildOutcome::Status::Died);
  EXPECT_NE(aborted.text.find("killed by signal " + std::to_string(SIGABRT)), std::string::npos) << aborted.text;
  EXPECT_NE(aborted.text.find("ai_assert failure in Parser.cpp(12): a == b"), std::string::npos) << aborted.text;

  const ChildOutcome segv = run_in_child([]() -> std::string {
    std::raise(SIGSEGV);
    return "not reached";
  });
  EXPECT_EQ(segv.status, ChildOutcome::Status::Died);
  EXPECT_NE(segv.text.find("killed by signal " + std::to_string(SIGSEGV)), std::string::npos) << segv.text;

  const ChildOutcome exited = run_in_child([]() -> std::string { ::_exit(7); });
  EXPECT_EQ(exited.status, ChildOutcome::Status::Died);
  EXPECT_NE(exited.text.find("exited with status 7"), std::string::npos) << exited.text;
}

TEST(ChildProcess, OnlyTheTailOfALongStderrEndsTheReport) {
  const ChildOutcome o = run_in_child(
      []() -> std::string {
        const std::string line(999, 'x');
        for (int i = 0; i < 300; ++i) std::fprintf(stderr, "%s\n", line.c_str());  // 300 kB: past the pipe
        std::fputs("the last words", stderr);
        std::abort();
      },
      100);
  ASSERT_EQ(o.status, ChildOutcome::Status::Died);
  EXPECT_LT(o.text.size(), 200u);
  EXPECT_NE(o.text.find("the last words"), std::string::npos);
}
