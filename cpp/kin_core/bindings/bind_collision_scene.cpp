#include "bindings.hpp"
#include "kin_core/batch_ik.hpp"
#include "kin_core/collision_scene.hpp"
#include "kin_core/parallel.hpp"

namespace kin_core::bindings {

void init_collision_scene(py::module_& m) {
  m.attr("NO_TAG") = kNoTag;
  py::class_<GraspedModule>(m, "GraspedModule",
                            "A module held by the gripper: a box fixed to the gripper (tool tip) frame.")
      .def(py::init([](const Eigen::Matrix4d& pose_in_tool, const Eigen::Vector3d& size, int tag) {
             GraspedModule g;
             g.pose_in_tool = checked_pose(pose_in_tool, "pose_in_tool");
             g.size = size;
             g.tag = tag;
             g.check();
             return g;
           }),
           py::arg("pose_in_tool"), py::arg("size"), py::arg("tag") = kNoTag,
           "The box's centre and axes in the gripper frame (4, 4), its size (3,), metres, and its module.")
      .def_static(
          "held_at",
          [](const ArmModel& arm, const Eigen::Matrix4d& base, const Eigen::VectorXd& q, const Eigen::Vector3d& center,
             const Eigen::Vector3d& size, int tag) {
            return GraspedModule::held_at(arm, checked_pose(base, "base"), q, center, size, tag);
          },
          py::arg("arm"), py::arg("base"), py::arg("q"), py::arg("center"), py::arg("size"), py::arg("tag") = kNoTag,
          "The module whose axis-aligned box (client frame: centre (3,), size (3,)) the gripper of the arm at "
          "q (dof,) mounted at base (4, 4) holds.")
      .def_property_readonly("pose_in_tool", [](const GraspedModule& g) { return Eigen::Matrix4d(g.pose_in_tool.matrix()); })
      .def_readonly("size", &GraspedModule::size)
      .def_readonly("tag", &GraspedModule::tag);

  py::class_<Collision>(m, "Collision", "What collided with what in one configuration.")
      .def_readonly("part", &Collision::part, "Index into ArmModel.capsules, or -1 for the grasped module.")
      .def_property_readonly(
          "obstacle",
          [](const Collision& c) {
            switch (c.obstacle) {
              case Collision::Obstacle::kBox:
                return "box";
              case Collision::Obstacle::kServicerBody:
                return "servicer_body";
              case Collision::Obstacle::kLink:
                return "link";
            }
            return "box";
          },
          "'box', 'servicer_body' or 'link' (the grasped module against a link).")
      .def_readonly("box_id", &Collision::box_id, "The box (lowest id of those overlapped), or -1.")
      .def_readonly("tag", &Collision::tag, "That box's tag (the module), or NO_TAG.")
      .def_readonly("link", &Collision::link, "Obstacle 'link': the capsule index, else -1.")
      .def_readonly("grasped_tag", &Collision::grasped_tag, "Part -1: the grasped module's tag.");
  py::class_<CollisionScene>(m, "CollisionScene",
                             "Obstacle boxes (client frame) against the arm's link capsules (FCL).")
      .def(py::init<std::shared_ptr<const ArmModel>>(), py::arg("arm"))
      .def("add_box", &CollisionScene::add_box, py::arg("center"), py::arg("size"),
           py::arg("tag") = kNoTag,
           "Adds an axis-aligned box: centre (3,) and size (3,), metres; returns its id.")
      .def("move_box", &CollisionScene::move_box, py::arg("id"), py::arg("center"),
           "Moves box `id` to centre (3,), metres.")
      .def("remove_box", &CollisionScene::remove_box, py::arg("id"), "Removes box `id`.")
      .def("__len__", &CollisionScene::size)
      .def(
          "is_collision_free",
          [](const CollisionScene& s, const Eigen::Matrix4d& base, const Eigen::VectorXd& q, int ignore_tag) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            py::gil_scoped_release release;
            return s.is_collision_free(b, q, ignore_tag);
          },
          py::arg("base"), py::arg("q"), py::arg("ignore_tag") = kNoTag,
          "True when the arm at q (dof,) mounted at base (4, 4) touches no box (boxes tagged "
          "ignore_tag are ignored) and no link past the first touches the servicer body.")
      .def(
          "distance",
          [](const CollisionScene& s, const Eigen::Matrix4d& base, const Eigen::VectorXd& q, int ignore_tag) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            py::gil_scoped_release release;
            return s.distance(b, q, ignore_tag);
          },
          py::arg("base"), py::arg("q"), py::arg("ignore_tag") = kNoTag,
          "Distance (m) from the arm's links to the nearest box; 0 on contact, inf if empty.")
      .def(
          "body_collides",
          [](const CollisionScene& s, const Eigen::Matrix4d& base) {
            return s.body_collides(checked_pose(base, "base"));
          },
          py::arg("base"), "True when the servicer body mounted at base (4, 4) overlaps a box.")
      .def(
          "first_collision",
          [](const CollisionScene& s, const Eigen::Matrix4d& base, const Eigen::VectorXd& q,
             const std::optional<GraspedModule>& grasped, const std::vector<int>& touched) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            MotionContacts contacts{grasped, touched};
            py::gil_scoped_release release;
            return s.first_collision(b, q, contacts);
          },
          py::arg("base"), py::arg("q"), py::arg("grasped") = py::none(), py::arg("touched") = std::vector<int>{},
          "The first collision (Collision) of the arm at q (dof,) mounted at base (4, 4), or None: links base "
          "to tool against the boxes and the servicer body, then the grasped module (GraspedModule) against "
          "boxes, body and links but the tool. The tool's tip may enter boxes tagged in touched, one tool "
          "radius deep.")
      .def("tag", &CollisionScene::tag, py::arg("id"), "The tag of box id.")
      .def(
          "are_collision_free",
          [](const CollisionScene& s, const Eigen::Matrix4d& base, const RowMatrixXd& qs, int ignore_tag,
             int threads) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            require_size("qs columns (joints)", s.arm().dof(), qs.cols());
            std::vector<char> free(static_cast<std::size_t>(qs.rows()), 0);
            {
              py::gil_scoped_release release;
              parallel_chunks(qs.rows(), worker_count(qs.rows() / 16 + 1, threads), [&](int, long begin, long end) {
                for (long i = begin; i < end; ++i) {
                  free[static_cast<std::size_t>(i)] = s.is_collision_free(b, qs.row(i).transpose(), ignore_tag);
                }
              });
            }
            py::array_t<bool> out(static_cast<py::ssize_t>(free.size()));
            auto w = out.mutable_unchecked<1>();
            for (std::size_t i = 0; i < free.size(); ++i) w(static_cast<py::ssize_t>(i)) = free[i] != 0;
            return out;
          },
          py::arg("base"), py::arg("qs"), py::arg("ignore_tag") = kNoTag, py::arg("threads") = 0,
          "Batch is_collision_free over qs (N, dof); returns (N,) bool.");
}

}  // namespace kin_core::bindings
