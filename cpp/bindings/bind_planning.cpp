// Python access to the sensor-planning problem. sensorplan.planner builds it from a Scenario and runs
// the engine on it; the evaluation itself never calls back into Python.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <limits>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/planning.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

py::dict viewpoint_dict(const Viewpoint& v, int dof) {
  py::dict d;
  d["alpha"] = v.alpha;
  d["beta"] = v.beta;
  d["distance"] = v.distance;
  d["valid"] = v.valid;
  d["repaired"] = v.repaired;
  d["repair_draws"] = v.repair_draws;
  d["joints"] = v.valid ? v.joints : Eigen::VectorXd::Constant(dof, std::nan(""));
  d["camera_pose"] = Eigen::Matrix4d(v.camera_pose.matrix());
  d["visible"] =
      py::array_t<bool>(static_cast<py::ssize_t>(v.visible.size()), reinterpret_cast<const bool*>(v.visible.data()));
  d["incidence"] = py::array_t<double>(static_cast<py::ssize_t>(v.incidence.size()), v.incidence.data());
  return d;
}

py::dict evaluation_dict(const PlanEvaluation& e, int dof) {
  py::dict d;
  py::list viewpoints;
  for (const Viewpoint& v : e.viewpoints) viewpoints.append(viewpoint_dict(v, dof));
  d["viewpoints"] = viewpoints;
  d["order"] = e.order;
  d["view_counts"] = py::array_t<int>(static_cast<py::ssize_t>(e.view_counts.size()), e.view_counts.data());
  py::array_t<double> cov({static_cast<py::ssize_t>(e.covariances.size()), py::ssize_t(3), py::ssize_t(3)});
  auto c = cov.mutable_unchecked<3>();
  for (std::size_t j = 0; j < e.covariances.size(); ++j)
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c(j, r, k) = e.covariances[j](r, k);
  d["covariances"] = cov;
  d["f1"] = e.f1;
  d["f2"] = e.f2;
  d["f3"] = e.f3;
  d["covered"] = e.covered;
  d["coverage"] = e.coverage;
  d["violation"] = e.violation;
  d["feasible"] = e.feasible;
  d["repairs"] = e.repairs;
  d["lost"] = e.lost;
  d["colliding_legs"] = e.colliding_legs;
  return d;
}

}  // namespace

void register_planning(py::module_& m) {
  py::class_<PlanningSettings>(m, "PlanningSettings", "Settings of the sensor-planning problem (planning.hpp).")
      .def(py::init<>())
      .def_readwrite("cameras", &PlanningSettings::cameras)
      .def_readwrite("intrinsics", &PlanningSettings::intrinsics)
      .def_readwrite("sphere_center", &PlanningSettings::sphere_center)
      .def_readwrite("sphere_radius", &PlanningSettings::sphere_radius)
      .def_readwrite("radius_min", &PlanningSettings::radius_min)
      .def_readwrite("radius_max", &PlanningSettings::radius_max)
      .def_readwrite("radius_levels", &PlanningSettings::radius_levels)
      .def_property_readonly("free_distance", &PlanningSettings::free_distance)
      .def_property_readonly("genes_per_camera", &PlanningSettings::genes_per_camera)
      .def_readwrite("azimuth_lower", &PlanningSettings::azimuth_lower)
      .def_readwrite("azimuth_upper", &PlanningSettings::azimuth_upper)
      .def_readwrite("elevation_lower", &PlanningSettings::elevation_lower)
      .def_readwrite("elevation_upper", &PlanningSettings::elevation_upper)
      .def_readwrite("min_views", &PlanningSettings::min_views)
      .def_readwrite("min_coverage", &PlanningSettings::min_coverage)
      .def_readwrite("coverage_objective", &PlanningSettings::coverage_objective)
      .def_readwrite("noise", &PlanningSettings::noise)
      .def_property(
          "accuracy", [](const PlanningSettings& s) { return std::string(accuracy_metric_name(s.accuracy)); },
          [](PlanningSettings& s, const std::string& v) { s.accuracy = accuracy_metric_from_name(v); })
      .def_property(
          "motion",
          [](const PlanningSettings& s) {
            const char* names[] = {"joint", "weighted", "time", "cartesian"};
            return std::string(names[static_cast<int>(s.motion)]);
          },
          [](PlanningSettings& s, const std::string& v) { s.motion = parse_motion_metric(v); })
      .def_readwrite("joint_weights", &PlanningSettings::joint_weights)
      .def_property(
          "order",
          [](const PlanningSettings& s) {
            return std::string(s.order == VisitingOrder::Genome ? "genome" : "shortest");
          },
          [](PlanningSettings& s, const std::string& v) { s.order = parse_visiting_order(v); })
      .def_property(
          "handling",
          [](const PlanningSettings& s) {
            return std::string(s.handling == ConstraintHandling::Dominance ? "dominance" : "penalty");
          },
          [](PlanningSettings& s, const std::string& v) { s.handling = parse_constraint_handling(v); })
      .def_readwrite("penalty", &PlanningSettings::penalty)
      .def_readwrite("repair_tries", &PlanningSettings::repair_tries)
      .def_property(
          "repair", [](const PlanningSettings& s) { return repair_scheme_name(s.repair); },
          [](PlanningSettings& s, const std::string& v) { s.repair = parse_repair_scheme(v); })
      .def_readwrite("repair_grid", &PlanningSettings::repair_grid)
      .def_readwrite("repair_refinements", &PlanningSettings::repair_refinements)
      .def_readwrite("write_back", &PlanningSettings::write_back)
      .def_readwrite("home", &PlanningSettings::home)
      .def_property(
          "base_pose", [](const PlanningSettings& s) { return Eigen::Matrix4d(s.base_pose.matrix()); },
          [](PlanningSettings& s, const Eigen::Matrix4d& p) {
            if (!p.allFinite()) SENSORPLAN_THROW(InvalidArgument, "base_pose must be finite");
            s.base_pose.matrix() = p;
          })
      .def_readwrite("cache_entries", &PlanningSettings::cache_entries)
      .def_readwrite("self_collision", &PlanningSettings::self_collision)
      .def_readwrite("path_collision", &PlanningSettings::path_collision)
      .def_property(
          "path_resolution", [](const PlanningSettings& s) { return s.path.resolution; },
          [](PlanningSettings& s, double v) { s.path.resolution = v; })
      .def_property(
          "self_collision_samples", [](const PlanningSettings& s) { return s.self_collision_options.samples; },
          [](PlanningSettings& s, int v) { s.self_collision_options.samples = v; })
      .def_property(
          "disabled_collisions", [](const PlanningSettings& s) { return s.self_collision_options.disabled; },
          [](PlanningSettings& s, const std::vector<std::pair<std::string, std::string>>& pairs) {
            // An SRDF's <disable_collisions>: its pairs replace the sampling.
            s.self_collision_options.disabled = pairs;
            s.self_collision_options.sample = false;
          })
      .def_property(
          "ik_restarts", [](const PlanningSettings& s) { return s.ik.restarts; },
          [](PlanningSettings& s, int v) { s.ik.restarts = v; })
      .def_property(
          "ik_iterations", [](const PlanningSettings& s) { return s.ik.max_iterations; },
          [](PlanningSettings& s, int v) { s.ik.max_iterations = v; });

  py::class_<PlanningProblem, ParallelProblem>(m, "PlanningProblem",
                                               "The paper's problem: n viewpoints scored by f1 (Eq. 3) and f2 (Eq. 5).")
      .def(py::init([](const PyRobot& robot, const Scene& scene, const PlanningSettings& settings) {
             return std::make_unique<PlanningProblem>(*robot.robot, scene, settings);
           }),
           py::arg("robot"), py::arg("scene"), py::arg("settings"))
      .def(
          "evaluate_plan",
          [](PlanningProblem& p, const Eigen::VectorXd& x) {
            PlanEvaluation e;
            {
              py::gil_scoped_release release;
              e = p.evaluate_plan(x);
            }
            return evaluation_dict(e, p.robot().dof());
          },
          py::arg("x"),
          "Everything about one plan (2n genes, 3n with a free distance): viewpoints, joints, view counts, "
          "covariances.")
      .def(
          "decode_viewpoint",
          [](PlanningProblem& p, double alpha, double beta, const Eigen::VectorXd& seed, double distance) {
            Viewpoint v;
            {
              py::gil_scoped_release release;
              v = p.decode_viewpoint(alpha, beta, seed, distance);
            }
            return viewpoint_dict(v, p.robot().dof());
          },
          py::arg("alpha"), py::arg("beta"), py::arg("seed") = Eigen::VectorXd(),
          py::arg("distance") = std::numeric_limits<double>::quiet_NaN(),
          "One viewpoint with its repair; distance (m from the centre) defaults to the fixed sphere's radius.")
      .def(
          "survey_seeds",
          [](PlanningProblem& p, int count, std::uint64_t seed, bool ladder) {
            py::gil_scoped_release release;
            return p.survey_seeds(count, seed, ladder);
          },
          py::arg("count"), py::arg("seed"), py::arg("ladder") = false)
      .def(
          "survey",
          [](PlanningProblem& p, double step, int threads) {
            SphereSurvey s;
            {
              py::gil_scoped_release release;
              s = p.survey(step, threads);
            }
            py::dict d;
            d["step"] = s.step;
            d["distances"] = s.distances;
            d["viewpoints"] = s.viewpoints;
            d["valid"] = s.valid;
            d["seen_from"] = py::array_t<int>(static_cast<py::ssize_t>(s.seen_from.size()), s.seen_from.data());
            return d;
          },
          py::arg("step") = 5.0, py::arg("threads") = 0,
          "Decodes a grid of the viewing sphere (step in degrees; at each survey distance with a free "
          "distance) from home without repair: how many grid viewpoints are valid and, per feature, how many "
          "valid ones see it.")
      .def(
          "self_collision",
          [](const PlanningProblem& p) {
            const SelfCollisionMatrix& matrix = p.self_collision();
            const auto& names = p.robot().link_names();
            std::vector<std::pair<std::string, std::string>> checked;
            for (const auto& [a, b] : matrix.checked) checked.emplace_back(names[a], names[b]);
            py::dict d;
            d["checked"] = checked;
            d["adjacent"] = matrix.adjacent;
            d["never"] = matrix.never;
            d["unproved"] = matrix.unproved;
            d["always"] = matrix.always;
            d["disabled"] = matrix.disabled;
            d["samples"] = matrix.samples;
            return d;
          },
          "The link pairs checked for self-collision, and how many were skipped and why.")
      .def("set_profiling", &PlanningProblem::set_profiling, py::arg("on"),
           "Measure the time spent in IK, collision, visibility, covariance and motion.")
      .def("statistics", [](const PlanningProblem& p) {
        const PlanningStatistics s = p.statistics();
        py::dict d;
        d["evaluations"] = s.evaluations;
        d["infeasible"] = s.infeasible;
        d["repaired_viewpoints"] = s.repaired_viewpoints;
        d["lost_viewpoints"] = s.lost_viewpoints;
        d["viewpoint_decodes"] = s.viewpoint_decodes;
        d["cache_hits"] = s.cache_hits;
        d["seconds"] =
            py::dict(py::arg("ik") = s.ik, py::arg("collision") = s.collision, py::arg("visibility") = s.visibility,
                     py::arg("covariance") = s.covariance, py::arg("motion") = s.motion);
        return d;
      });
}

}  // namespace sensorplan::bindings
