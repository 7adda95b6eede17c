// Non-dominated sorting and crowding distance (sorting.hpp).
#include <pybind11/eigen.h>

#include <cstddef>
#include <vector>

#include "array_args.hpp"
#include "bindings.hpp"
#include "sensorplan/sorting.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

void register_sorting(py::module_& m) {
  m.def(
      "non_dominated_sort",
      [](const RowMatrixXd& F, const Eigen::VectorXd& violation) {
        Fronts fronts;
        non_dominated_sort(F, violation, fronts);
        return to_array(fronts.rank);
      },
      py::arg("F"), py::arg("violation"));

  m.def(
      "crowding_distance",
      [](const RowMatrixXd& F) {
        std::vector<int> members(static_cast<size_t>(F.rows()));
        for (size_t i = 0; i < members.size(); ++i) members[i] = static_cast<int>(i);
        std::vector<double> distance;
        crowding_distance(F, members, distance);
        return to_array(distance);
      },
      py::arg("F"));
}

}  // namespace sensorplan::bindings
