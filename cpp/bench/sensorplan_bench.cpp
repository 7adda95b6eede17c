// Standalone benchmark of sensorplan's C++ core; prints one JSON object, one section per area.
#include <chrono>
#include <iostream>
#include <sstream>
#include <string>

// ============================================================================== bench: nsga2 ====
#include "sensorplan/nsga2.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/problems.hpp"

namespace {

// NSGA-II on ZDT1 (30 variables, SBX 0.9 / 20, PM 1/n / 20): generations per second and where the
// time goes, for a small and a large population, on one thread (ZDT1's evaluation is too cheap to
// gain from threads; a problem whose evaluation costs microseconds is what they are for).
std::string bench_nsga2() {
  using namespace sensorplan;
  auto zdt1 = make_zdt(1, 30);
  std::ostringstream out;
  out.precision(4);
  out << "\"nsga2\": {\"problem\": \"zdt1\", \"n_var\": 30, \"runs\": [";
  bool first = true;
  for (int pop_size : {100, 1000}) {
    {
      const int threads = 1;
      Nsga2Settings s;
      s.pop_size = pop_size;
      s.generations = pop_size == 100 ? 1000 : 100;
      s.threads = threads;
      Nsga2 engine(*zdt1, s);
      const auto t0 = std::chrono::steady_clock::now();
      run_nsga2(engine, s, {});
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Nsga2Timings& t = engine.timings();
      out << (first ? "" : ", ") << "{\"pop_size\": " << pop_size
          << ", \"threads\": " << resolve_threads(threads) << ", \"generations\": " << s.generations
          << ", \"generations_per_second\": " << s.generations / wall
          << ", \"seconds\": {\"total\": " << wall << ", \"evaluation\": " << t.evaluation
          << ", \"sorting\": " << t.sorting << ", \"crowding\": " << t.crowding
          << ", \"variation\": " << t.variation << "}}";
      first = false;
    }
  }
  out << "]}";
  return out.str();
}

}  // namespace
// ========================================================================== end bench: nsga2 ====

int main() {
  std::cout << "{\n";
  std::cout << "  " << bench_nsga2() << "\n";
  std::cout << "}\n";
  return 0;
}
