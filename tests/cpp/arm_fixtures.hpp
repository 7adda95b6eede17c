// Small arms of collision spheres, the PUMA 560 and a scene far from them, shared by the
// self-collision, pair-map, path-check and disk-cache tests.
#pragma once

#include <string>
#include <utility>

#include "scene_fixtures.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/scene.hpp"

namespace scene_fixtures {

// l0..l4, bodies 0..4. l0 and l2 (centres 0.5 m out on links 1 and 2) touch when |cos(q2/2)| < 0.2;
// l3's sphere (radius 2) always touches l0 and l1; l4's sphere 5 m up touches nothing.
inline sp::Robot spheres_arm() {
  const std::string urdf =
      "<robot name='spheres'>" + sphere_link("l0", 0.1, "0 0 0") + sphere_link("l1", 0.05, "0.25 0 0.3") +
      sphere_link("l2", 0.1, "0.5 0 0") + sphere_link("l3", 2.0, "0 0 0") + sphere_link("l4", 0.02, "0 0 5") +
      revolute_z_joint("j1", "l0", "l1", "0 0 0") + revolute_z_joint("j2", "l1", "l2", "0.5 0 0") +
      revolute_z_joint("j3", "l2", "l3", "0.5 0 0") + revolute_z_joint("j4", "l3", "l4", "0 0 0") + "</robot>";
  return sp::Robot::from_urdf_string(urdf, "l0", "l4");
}

// Four spheres on three joints: the pairs (0, 2) and (0, 3) come near each other as the joints turn.
inline sp::Robot pair_map_arm() {
  const std::string urdf = "<robot name='s'>" + sphere_link("l0", 0.1, "0 0 0") +
                           sphere_link("l1", 0.05, "0.25 0 0.3") + sphere_link("l2", 0.1, "0.5 0 0") +
                           sphere_link("l3", 0.05, "0.3 0 0") + revolute_z_joint("j1", "l0", "l1", "0 0 0") +
                           revolute_z_joint("j2", "l1", "l2", "0.5 0 0") +
                           revolute_z_joint("j3", "l2", "l3", "0.5 0 0") + "</robot>";
  return sp::Robot::from_urdf_string(urdf, "l0", "l3");
}

// A box and one feature 20 m away: nothing of the arms above can meet them (the environment's
// solids can, when given).
inline sp::Scene far_scene(sp::Environment environment = sp::Environment()) {
  const sp::Mesh far = box_mesh(Vector3d(20, 0, 0), Vector3d(20.1, 0.1, 0.1));
  return sp::Scene(far, sp::Features({Vector3d(20, 0, 0.1)}, {Vector3d::UnitZ()}), std::move(environment));
}

// The bundled PUMA 560, its camera the tip.
inline sp::Robot puma560() {
  return sp::Robot::from_urdf_file(std::string(SENSORPLAN_DATA_DIR) + "/robots/puma560.urdf", "base_link",
                                   "camera_optical_frame");
}

}  // namespace scene_fixtures
