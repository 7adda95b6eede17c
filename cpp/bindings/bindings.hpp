// One register_<area> per header of cpp/include/sensorplan, each in bind_<area>.cpp.
#pragma once

#include <pybind11/pybind11.h>

namespace sensorplan::bindings {

void register_errors(pybind11::module_& m);
void register_problems(pybind11::module_& m);
void register_nsga2(pybind11::module_& m);

}  // namespace sensorplan::bindings
