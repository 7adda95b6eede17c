// One register_<area> per header of cpp/include/sensorplan, each in bind_<area>.cpp.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>

#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

namespace sensorplan::bindings {

// The Robot behind Python's _core._Robot, with its own solver for calls from Python; such calls hold
// the GIL, so one solver suffices. Other bindings take a robot as this type.
struct PyRobot {
  explicit PyRobot(Robot r) : robot(std::make_shared<Robot>(std::move(r))), solver(*robot) {}
  std::shared_ptr<Robot> robot;
  KinematicsSolver solver;
};

void register_errors(pybind11::module_& m);
void register_mesh(pybind11::module_& m);
void register_features(pybind11::module_& m);
void register_environment(pybind11::module_& m);
void register_scene(pybind11::module_& m);
void register_robot_collision(pybind11::module_& m);
void register_robot(pybind11::module_& m);
void register_motion(pybind11::module_& m);
void register_camera(pybind11::module_& m);
void register_uncertainty(pybind11::module_& m);
void register_problem(pybind11::module_& m);
void register_problems(pybind11::module_& m);
void register_nsga2(pybind11::module_& m);
void register_sorting(pybind11::module_& m);
void register_planning(pybind11::module_& m);

}  // namespace sensorplan::bindings
