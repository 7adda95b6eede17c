// Settings shared by the engine's tests: the usual population on a ZDT problem, a fixed seed.
#pragma once

#include "sensorplan/nsga2.hpp"

namespace sensorplan::fixtures {

inline Nsga2Settings zdt_settings(int generations) {
  Nsga2Settings s;
  s.pop_size = 100;
  s.generations = generations;
  s.seed = 42;
  return s;
}

}  // namespace sensorplan::fixtures
