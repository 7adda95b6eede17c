// Python access to Robot (robot.hpp: URDF/DH, FK) with its solver (ik.hpp: IK, link frames), one
// class since Python holds them together. Bound as _core._Robot; sensorplan.kinematics.Robot wraps
// it with the documented API and numpy conversions.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

Eigen::Isometry3d to_isometry(const Eigen::Matrix4d& m, const char* what) {
  if (!m.allFinite()) SENSORPLAN_THROW(InvalidArgument, what, " must be finite");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    SENSORPLAN_THROW(InvalidArgument, what, " must be a homogeneous transform (last row 0 0 0 1)");
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() <= 0.0) {
    SENSORPLAN_THROW(InvalidArgument, what, ": the upper-left 3x3 block is not a rotation matrix");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = R;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

}  // namespace

void register_robot(py::module_& m) {
  py::class_<DhRow>(m, "DhRow")
      .def(py::init([](double a, double alpha, double d, double theta_offset, double lower, double upper,
                       double max_velocity) { return DhRow{a, alpha, d, theta_offset, lower, upper, max_velocity}; }),
           py::arg("a"), py::arg("alpha"), py::arg("d"), py::arg("theta_offset") = 0.0, py::arg("lower") = -M_PI,
           py::arg("upper") = M_PI, py::arg("max_velocity") = 1.0);

  py::class_<PyRobot>(m, "_Robot")
      .def_static(
          "from_urdf_file",
          [](const std::string& path, const std::string& base, const std::string& tip,
             const std::vector<std::string>& package_dirs) {
            return std::make_unique<PyRobot>(Robot::from_urdf_file(path, base, tip, package_dirs));
          },
          py::arg("path"), py::arg("base_link") = "", py::arg("tip_link") = "",
          py::arg("package_dirs") = std::vector<std::string>{})
      .def_static(
          "from_urdf_string",
          [](const std::string& xml, const std::string& base, const std::string& tip, const std::string& source,
             const std::string& mesh_dir, const std::vector<std::string>& package_dirs) {
            return std::make_unique<PyRobot>(Robot::from_urdf_string(xml, base, tip, source, mesh_dir, package_dirs));
          },
          py::arg("xml"), py::arg("base_link") = "", py::arg("tip_link") = "", py::arg("source") = "<string>",
          py::arg("mesh_dir") = "", py::arg("package_dirs") = std::vector<std::string>{})
      .def_static(
          "from_dh",
          [](const std::vector<DhRow>& rows, const Eigen::Matrix4d& tool) {
            return std::make_unique<PyRobot>(Robot::from_dh(rows, to_isometry(tool, "tool")));
          },
          py::arg("rows"), py::arg("tool"))
      .def(
          "with_camera_mount",
          [](const PyRobot& r, const std::string& parent, const Eigen::Matrix4d& mount,
             const Eigen::Vector3d& body_size, const Eigen::Vector3d& body_offset) {
            return std::make_unique<PyRobot>(
                r.robot->with_camera_mount(parent, to_isometry(mount, "camera mount"), body_size, body_offset));
          },
          py::arg("parent"), py::arg("mount"), py::arg("body_size") = Eigen::Vector3d::Zero(),
          py::arg("body_offset") = Eigen::Vector3d::Zero())
      .def(
          "with_ik_solver",
          [](const PyRobot& r, const std::string& choice) {
            return std::make_unique<PyRobot>(r.robot->with_ik_solver(choice));
          },
          py::arg("choice"))
      .def_property_readonly("ik_solver", [](const PyRobot& r) { return r.robot->ik_solver(); })
      .def_property_readonly("dof", [](const PyRobot& r) { return r.robot->dof(); })
      .def_property_readonly("joint_names", [](const PyRobot& r) { return r.robot->joint_names(); })
      .def_property_readonly("link_names", [](const PyRobot& r) { return r.robot->link_names(); })
      .def_property_readonly("lower", [](const PyRobot& r) { return r.robot->lower(); })
      .def_property_readonly("upper", [](const PyRobot& r) { return r.robot->upper(); })
      .def_property_readonly("max_velocity", [](const PyRobot& r) { return r.robot->max_velocity(); })
      .def_property_readonly("base_link", [](const PyRobot& r) { return r.robot->base_link(); })
      .def_property_readonly("tip_link", [](const PyRobot& r) { return r.robot->tip_link(); })
      .def_property_readonly("urdf_path", [](const PyRobot& r) { return r.robot->urdf_path(); })
      .def_property_readonly("n_collision_shapes", [](const PyRobot& r) { return r.robot->collision_shapes().size(); })
      .def_property_readonly("collision_shapes",
                             [](const PyRobot& r) {
                               static const char* kinds[] = {"box", "cylinder", "sphere", "mesh"};
                               py::list out;
                               for (const auto& s : r.robot->collision_shapes()) {
                                 py::dict d;
                                 d["kind"] = kinds[static_cast<int>(s.kind)];
                                 d["size"] = s.size;
                                 d["mesh_path"] = s.mesh_path;
                                 d["origin"] = Eigen::Matrix4d(s.origin.matrix());
                                 d["link"] = s.link;
                                 d["link_name"] = s.link_name;
                                 out.append(d);
                               }
                               return out;
                             })
      .def(
          "fk", [](PyRobot& r, const Eigen::VectorXd& q) -> Eigen::Matrix4d { return r.solver.fk(q).matrix(); },
          py::arg("q"))
      .def(
          "link_frames",
          [](PyRobot& r, const Eigen::VectorXd& q) {
            std::vector<Eigen::Isometry3d> frames;
            r.solver.link_frames(q, frames);
            std::vector<Eigen::Matrix4d> out;
            for (const auto& f : frames) out.push_back(f.matrix());
            return out;
          },
          py::arg("q"))
      .def(
          "ik",
          [](PyRobot& r, const Eigen::Matrix4d& pose, const Eigen::VectorXd& seed, bool free_roll)
              -> std::optional<Eigen::VectorXd> { return r.solver.ik(to_isometry(pose, "pose"), seed, free_roll); },
          py::arg("pose"), py::arg("seed"), py::arg("free_roll") = true)
      .def("within_limits", [](const PyRobot& r, const Eigen::VectorXd& q) { return r.robot->within_limits(q); });
}

}  // namespace sensorplan::bindings
