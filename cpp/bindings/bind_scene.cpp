// Python bindings of scene.hpp: Mesh, Features, Box, Environment, Scene, and _RobotCollision (wrapped
// by sensorplan.scene.RobotCollision, which takes a sensorplan.Robot). Arrays in and out are numpy
// (points (N, 3), poses (4, 4) or (n, 4, 4), camera matrices (3, 3)); batch calls release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <sstream>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/scene.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace sensorplan::bindings {

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<long long, py::array::c_style | py::array::forcecast>;

// Rows of an (N, 3) array.
template <typename Vector, typename Array>
std::vector<Vector> rows3(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) {
    SENSORPLAN_THROW(InvalidArgument, name, " must have shape (N, 3), got ndim ", a.ndim());
  }
  std::vector<Vector> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.template unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(i)][k] = static_cast<typename Vector::Scalar>(r(i, k));
  }
  return out;
}

DoubleArray points_array(const std::vector<Eigen::Vector3d>& points) {
  DoubleArray out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = points[i][k];
  }
  return out;
}

py::array_t<bool> bool_array(const std::vector<std::uint8_t>& flags, std::vector<py::ssize_t> shape) {
  py::array_t<bool> out(shape);
  bool* w = out.mutable_data();
  for (std::size_t i = 0; i < flags.size(); ++i) w[i] = flags[i] != 0;
  return out;
}

Eigen::Isometry3d rigid_pose(const Eigen::Matrix4d& m, const char* name) {
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)) ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0.0) {
    SENSORPLAN_THROW(InvalidArgument, name, " must be a rigid 4x4 transform (rotation, translation, last row 0 0 0 1)");
  }
  Eigen::Isometry3d pose;
  pose.matrix() = m;
  return pose;
}

Intrinsics intrinsics_from(const Eigen::Matrix3d& K, int width, int height) {
  if (K(0, 1) != 0.0 || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    SENSORPLAN_THROW(InvalidArgument, "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  }
  Intrinsics in{K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height};
  in.validate();
  return in;
}

std::vector<Camera> cameras_from(const DoubleArray& poses, const Intrinsics& intrinsics) {
  if (poses.ndim() != 3 || poses.shape(1) != 4 || poses.shape(2) != 4) {
    SENSORPLAN_THROW(InvalidArgument, "camera poses must have shape (n, 4, 4), got ndim ", poses.ndim());
  }
  std::vector<Camera> cameras;
  auto r = poses.unchecked<3>();
  for (py::ssize_t i = 0; i < poses.shape(0); ++i) {
    Eigen::Matrix4d m;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) m(a, b) = r(i, a, b);
    }
    cameras.emplace_back(intrinsics, rigid_pose(m, "camera pose"));
  }
  return cameras;
}

// The (n, m) visibility matrix and incidence angles, computed without the GIL.
py::tuple visibility_arrays(const Scene& scene, const std::vector<Camera>& cameras, int threads) {
  VisibilityMatrix v;
  {
    py::gil_scoped_release release;
    v = scene.visibility(cameras, threads);
  }
  const std::vector<py::ssize_t> shape = {v.cameras, v.features};
  py::array_t<double> incidence(shape);
  std::copy(v.incidence.begin(), v.incidence.end(), incidence.mutable_data());
  return py::make_tuple(bool_array(v.visible, shape), incidence);
}

// One boolean per segment origin_i -> target_i, in parallel without the GIL.
template <typename Test>
py::array_t<bool> per_segment(const DoubleArray& origins, const DoubleArray& targets, int threads, Test&& test) {
  const auto o = rows3<Eigen::Vector3d>(origins, "origins");
  const auto t = rows3<Eigen::Vector3d>(targets, "targets");
  if (o.size() != t.size()) {
    SENSORPLAN_THROW(InvalidArgument, "origins and targets differ in length: ", o.size(), " and ", t.size());
  }
  std::vector<std::uint8_t> out(o.size());
  {
    py::gil_scoped_release release;
    parallel_for(static_cast<long>(o.size()), threads, [&](long i, int) {
      const auto k = static_cast<std::size_t>(i);
      out[k] = test(o[k], t[k]);
    });
  }
  return bool_array(out, {static_cast<py::ssize_t>(out.size())});
}

template <typename Test>
py::array_t<bool> per_point(const DoubleArray& points, Test&& test) {
  const auto p = rows3<Eigen::Vector3d>(points, "points");
  std::vector<std::uint8_t> out(p.size());
  {
    py::gil_scoped_release release;
    for (std::size_t k = 0; k < p.size(); ++k) out[k] = test(p[k]);
  }
  return bool_array(out, {static_cast<py::ssize_t>(out.size())});
}

// A robot's collision checker with the robot kept alive, and one solver for calls from Python (they
// hold the GIL); batches use one solver per thread.
struct PyRobotCollision {
  PyRobotCollision(const PyRobot& r, const Scene& scene, const Eigen::Isometry3d& base_pose,
                   const RobotCollisionOptions& options)
      : robot(r.robot), collision(*robot, scene, base_pose, options), solver(*robot) {}
  std::shared_ptr<Robot> robot;
  RobotCollision collision;
  KinematicsSolver solver;

  std::optional<RobotContact> first_contact(const Eigen::VectorXd& q) {
    std::vector<Eigen::Isometry3d> frames;
    solver.link_frames(q, frames);
    return collision.first_contact(frames);
  }
};

py::object contact_dict(const std::optional<RobotContact>& c) {
  if (!c) return py::none();
  return py::dict("shape"_a = c->shape, "link"_a = c->link_name, "obstacle"_a = c->obstacle);
}

std::optional<Box> optional_box(const py::object& b) {
  if (b.is_none()) return std::nullopt;
  return b.cast<Box>();
}

}  // namespace

void register_scene(py::module_& m) {
  py::class_<Mesh>(m, "Mesh", "A triangle mesh with its FCL bounding-volume hierarchy (metres).")
      .def(py::init([](const DoubleArray& vertices, const IndexArray& faces, const std::string& source) {
             return Mesh(rows3<Eigen::Vector3d>(vertices, "vertices"), rows3<Eigen::Vector3i>(faces, "faces"), source);
           }),
           "vertices"_a, "faces"_a, "source"_a = "<arrays>")
      .def_static(
          "load", [](const std::filesystem::path& path, const Eigen::Vector3d& scale) { return Mesh::load(path.string(), scale); },
          "path"_a, "scale"_a = Eigen::Vector3d(Eigen::Vector3d::Ones()),
          "Read a mesh file (STL, OBJ, PLY, DAE, ... via assimp), in metres; `scale` multiplies the coordinates.\n"
          "Raises FileNotFoundError, or ValueError naming the file.")
      .def_property_readonly("vertices", [](const Mesh& s) { return points_array(s.vertices()); })
      .def_property_readonly("faces",
                             [](const Mesh& s) {
                               py::array_t<long long> out({static_cast<py::ssize_t>(s.num_triangles()), py::ssize_t{3}});
                               auto w = out.mutable_unchecked<2>();
                               for (int f = 0; f < s.num_triangles(); ++f) {
                                 for (int k = 0; k < 3; ++k) w(f, k) = s.faces()[static_cast<std::size_t>(f)][k];
                               }
                               return out;
                             })
      .def_property_readonly("face_normals",
                             [](const Mesh& s) {
                               std::vector<Eigen::Vector3d> n;
                               for (int f = 0; f < s.num_triangles(); ++f) n.push_back(s.face_normal(f));
                               return points_array(n);
                             })
      .def_property_readonly("num_triangles", &Mesh::num_triangles)
      .def_property_readonly("dropped_degenerate", &Mesh::dropped_degenerate)
      .def_property_readonly("source", &Mesh::source)
      .def_property_readonly("surface_area", &Mesh::surface_area)
      .def_property_readonly("bounds",
                             [](const Mesh& s) {
                               return points_array({s.bounds().min(), s.bounds().max()});
                             })
      .def("transformed",
           [](const Mesh& s, const Eigen::Matrix4d& pose) { return s.transformed(rigid_pose(pose, "pose")); },
           "pose"_a)
      .def(
          "occluded",
          [](const Mesh& s, const DoubleArray& origins, const DoubleArray& targets, double end_epsilon, int threads) {
            return per_segment(origins, targets, threads, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) {
              return s.occluded(o, t, end_epsilon);
            });
          },
          "origins"_a, "targets"_a, "end_epsilon"_a = 1e-4, "threads"_a = 0,
          "(N,) bool: the segment origins[i] -> targets[i] crosses the mesh, its last `end_epsilon` metres at\n"
          "the target excluded (a target on the surface does not block itself). In parallel, without the GIL.")
      .def(
          "contains", [](const Mesh& s, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return s.contains(p); });
          },
          "points"_a, "(N,) bool: the point is inside the closed surface (ray parity).")
      .def("__repr__", [](const Mesh& s) {
        std::ostringstream out;
        out << "Mesh('" << s.source() << "', " << s.vertices().size() << " vertices, " << s.num_triangles()
            << " triangles)";
        return out.str();
      });

  py::class_<Features>(m, "Features", "Target features: points on the object with outward unit normals.")
      .def(py::init([](const DoubleArray& points, const DoubleArray& normals) {
             return Features(rows3<Eigen::Vector3d>(points, "points"), rows3<Eigen::Vector3d>(normals, "normals"));
           }),
           "points"_a, "normals"_a)
      .def_static(
          "load", [](const std::filesystem::path& path) { return Features::load_csv(path.string()); }, "path"_a)
      .def_static("sample", &Features::sample, "mesh"_a, "count"_a, "min_spacing"_a, "seed"_a,
                  "`count` points area-weighted on the mesh, at least `min_spacing` m apart, with their faces'\n"
                  "normals; the same for the same seed. ValueError if the spacing cannot be met.")
      .def_property_readonly("points", [](const Features& f) { return points_array(f.points); })
      .def_property_readonly("normals", [](const Features& f) { return points_array(f.normals); })
      .def("transformed",
           [](const Features& f, const Eigen::Matrix4d& pose) { return f.transformed(rigid_pose(pose, "pose")); },
           "pose"_a)
      .def("__len__", &Features::size)
      .def("__repr__", [](const Features& f) { return "Features(" + std::to_string(f.size()) + ")"; });

  py::class_<Box>(m, "Box", "An oriented box: centre, full side lengths, rotation (box to world).")
      .def(py::init([](const Eigen::Vector3d& center, const Eigen::Vector3d& size, const Eigen::Matrix3d& rotation) {
             return Box{center, size, rotation};
           }),
           "center"_a, "size"_a, "rotation"_a = Eigen::Matrix3d(Eigen::Matrix3d::Identity()))
      .def_readonly("center", &Box::center)
      .def_readonly("size", &Box::size)
      .def_readonly("rotation", &Box::rotation);

  py::class_<Environment>(m, "Environment", "A table (plane z = table_height, or a box) and box obstacles.")
      .def(py::init([](std::optional<double> table_height, const py::object& table_box, std::vector<Box> obstacles) {
             return Environment(table_height, optional_box(table_box), std::move(obstacles));
           }),
           "table_height"_a = py::none(), "table_box"_a = py::none(), "obstacles"_a = std::vector<Box>{})
      .def_property_readonly("table_height", &Environment::table_height)
      .def_property_readonly("table_box", &Environment::table_box)
      .def_property_readonly("obstacles", &Environment::obstacles)
      .def(
          "contains", [](const Environment& e, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return e.contains(p); });
          },
          "points"_a)
      .def(
          "occluded",
          [](const Environment& e, const DoubleArray& origins, const DoubleArray& targets, double end_epsilon) {
            return per_segment(origins, targets, 1, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) {
              return e.occluded(o, t, end_epsilon);
            });
          },
          "origins"_a, "targets"_a, "end_epsilon"_a = 1e-4);

  py::class_<Scene>(m, "Scene", "The object, its features and the environment: visibility (paper §4.2).")
      .def(py::init([](Mesh object, Features features, const py::object& environment, double max_incidence,
                       double image_margin, double end_epsilon) {
             VisibilityOptions options{max_incidence, image_margin, end_epsilon};
             Environment env = environment.is_none() ? Environment() : environment.cast<Environment>();
             return Scene(std::move(object), std::move(features), std::move(env), options);
           }),
           "object"_a, "features"_a, "environment"_a = py::none(), "max_incidence"_a = 80.0,
           "image_margin"_a = 0.0, "end_epsilon"_a = 1e-4)
      .def_property_readonly("object", &Scene::object)
      .def_property_readonly("features", &Scene::features)
      .def_property_readonly("environment", &Scene::environment)
      .def_property_readonly("max_incidence", [](const Scene& s) { return s.options().max_incidence; })
      .def_property_readonly("image_margin", [](const Scene& s) { return s.options().image_margin; })
      .def_property_readonly("end_epsilon", [](const Scene& s) { return s.options().end_epsilon; })
      .def(
          "visibility",
          [](const Scene& s, const DoubleArray& poses, const Eigen::Matrix3d& K, int width, int height, int threads) {
            return visibility_arrays(s, cameras_from(poses, intrinsics_from(K, width, height)), threads);
          },
          "poses"_a, "K"_a, "width"_a, "height"_a, "threads"_a = 0,
          "Visibility of every feature from n cameras given by their (n, 4, 4) camera-to-world poses (OpenCV\n"
          "axes), camera matrix K (3, 3) and image size: a tuple of the (n, m) bool visibility matrix and\n"
          "the (n, m) incidence angles in degrees. Visible: incidence <= max_incidence, in front of the\n"
          "camera, inside the image with image_margin pixels to spare, line of sight clear of the object and\n"
          "the environment. In parallel, without the GIL.")
      .def(
          "visibility",
          [](const Scene& s, const std::vector<const Camera*>& cameras, int threads) {
            std::vector<Camera> owned;
            for (const Camera* camera : cameras) {
              if (camera == nullptr) SENSORPLAN_THROW(InvalidArgument, "cameras must be sensorplan.Camera objects, got None");
              owned.push_back(*camera);
            }
            return visibility_arrays(s, owned, threads);
          },
          "cameras"_a, "threads"_a = 0, "The same for a list of sensorplan.Camera.")
      .def(
          "occluded",
          [](const Scene& s, const DoubleArray& origins, const DoubleArray& targets, int threads) {
            return per_segment(origins, targets, threads,
                               [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) { return s.occluded(o, t); });
          },
          "origins"_a, "targets"_a, "threads"_a = 0,
          "(N,) bool: the segment is blocked by the object or the environment (target end excluded).")
      .def(
          "position_blocked", [](const Scene& s, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return s.position_blocked(p); });
          },
          "points"_a, "(N,) bool: a camera cannot be there (inside the object, below the table, in an obstacle).");

  py::class_<PyRobotCollision>(m, "_RobotCollision")
      .def(py::init([](const PyRobot& robot, const Scene& scene, const Eigen::Matrix4d& base_pose,
                       std::vector<int> table_contact_links) {
             return std::make_unique<PyRobotCollision>(robot, scene, rigid_pose(base_pose, "base_pose"),
                                                       RobotCollisionOptions{std::move(table_contact_links)});
           }),
           "robot"_a, "scene"_a, "base_pose"_a, "table_contact_links"_a)
      .def_property_readonly("num_shapes", [](const PyRobotCollision& c) { return c.collision.num_shapes(); })
      .def("in_collision", [](PyRobotCollision& c, const Eigen::VectorXd& q) { return c.first_contact(q).has_value(); },
           "q"_a)
      .def("first_contact", [](PyRobotCollision& c, const Eigen::VectorXd& q) { return contact_dict(c.first_contact(q)); },
           "q"_a)
      .def(
          "in_collision_batch",
          [](PyRobotCollision& c, const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& qs,
             int threads) {
            if (qs.cols() != c.robot->dof()) {
              SENSORPLAN_THROW(InvalidArgument, "configurations must have shape (k, ", c.robot->dof(), "), got (",
                               qs.rows(), ", ", qs.cols(), ")");
            }
            std::vector<std::uint8_t> out(static_cast<std::size_t>(qs.rows()));
            {
              py::gil_scoped_release release;
              const int nt = resolve_threads(threads);
              std::vector<std::unique_ptr<KinematicsSolver>> solvers;
              for (int t = 0; t < nt; ++t) solvers.push_back(std::make_unique<KinematicsSolver>(*c.robot));
              std::vector<std::vector<Eigen::Isometry3d>> frames(static_cast<std::size_t>(nt));
              parallel_for(qs.rows(), nt, [&](long i, int t) {
                const auto k = static_cast<std::size_t>(t);
                solvers[k]->link_frames(qs.row(i).transpose(), frames[k]);
                out[static_cast<std::size_t>(i)] = c.collision.in_collision(frames[k]);
              });
            }
            return bool_array(out, {static_cast<py::ssize_t>(out.size())});
          },
          "configurations"_a, "threads"_a = 0)
      .def(
          "in_collision_frames",
          [](const PyRobotCollision& c, const DoubleArray& frames) {
            if (frames.ndim() != 3 || frames.shape(1) != 4 || frames.shape(2) != 4) {
              SENSORPLAN_THROW(InvalidArgument, "link frames must have shape (links, 4, 4)");
            }
            std::vector<Eigen::Isometry3d> poses;
            auto r = frames.unchecked<3>();
            for (py::ssize_t i = 0; i < frames.shape(0); ++i) {
              Eigen::Matrix4d f;
              for (int a = 0; a < 4; ++a) {
                for (int b = 0; b < 4; ++b) f(a, b) = r(i, a, b);
              }
              poses.push_back(rigid_pose(f, "link frame"));
            }
            return c.collision.in_collision(poses);
          },
          "frames"_a);
}

}  // namespace sensorplan::bindings
