#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "sensorplan's C++ core. Use the public API in the sensorplan package instead.";
  m.attr("__version__") = SENSORPLAN_VERSION;
#ifdef SENSORPLAN_WITH_OPENMP
  m.attr("with_openmp") = true;
#else
  m.attr("with_openmp") = false;
#endif
  using namespace sensorplan::bindings;
  register_errors(m);
  register_robot(m);
  register_motion(m);
  register_camera(m);
  register_mesh(m);
  register_features(m);
  register_environment(m);
  register_scene(m);            // after camera, mesh, features, environment: its signatures name their types
  register_robot_collision(m);  // after the robot and the scene, for the same reason
  register_uncertainty(m);
  register_problem(m);  // before the problems, the engine and the planner: their signatures name it
  register_problems(m);
  register_nsga2(m);
  register_sorting(m);
  register_planning(m);
}
