// Python access to the motion cost f2 (Eq. 5) of a sequence of joint configurations.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/motion.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

void register_motion(py::module_& m) {
  m.def(
      "motion_cost",
      [](PyRobot& r, const Eigen::MatrixXd& joints, const std::string& metric, const std::string& order,
         const Eigen::VectorXd& weights) {
        if (joints.cols() != r.robot->dof()) {
          SENSORPLAN_THROW(InvalidArgument, "joints must have shape (n, ", r.robot->dof(), "), got (", joints.rows(),
                           ", ", joints.cols(), ")");
        }
        const MotionModel model = MotionModel::for_robot(*r.robot, parse_motion_metric(metric), weights);
        const VisitingOrder visiting = parse_visiting_order(order);
        std::vector<Eigen::VectorXd> qs;
        for (Eigen::Index i = 0; i < joints.rows(); ++i) {
          qs.emplace_back(joints.row(i).transpose());
          r.robot->check_configuration(qs.back());
        }
        const Eigen::MatrixXd psi = motion_matrix(model, qs, &r.solver);
        std::vector<int> sequence(qs.size());
        for (std::size_t i = 0; i < sequence.size(); ++i) sequence[i] = static_cast<int>(i);
        if (visiting == VisitingOrder::Shortest) sequence = shortest_order(psi);
        return py::make_tuple(path_cost(psi, sequence), sequence);
      },
      py::arg("robot"), py::arg("joints"), py::arg("metric") = "joint", py::arg("order") = "genome",
      py::arg("weights") = Eigen::VectorXd());
  m.def("shortest_order", &shortest_order, py::arg("psi"));
}

}  // namespace sensorplan::bindings
