#include <array>
#include <mutex>

#include "bindings.hpp"
#include "kin_core/grasp_confirmer.hpp"

namespace kin_core::bindings {
namespace {

// The confirmer plus a lock: its IK solver is not thread-safe, and confirm() releases the GIL.
struct LockedGraspConfirmer {
  LockedGraspConfirmer(std::shared_ptr<const ArmModel> arm, std::shared_ptr<const WorkspaceModel> model,
                       IkOptions options)
      : confirmer(std::move(arm), std::move(model), options) {}
  GraspConfirmer confirmer;
  std::mutex mutex;
};

std::vector<SceneCell> cells_from_rows(const std::vector<std::array<int, 4>>& rows) {
  std::vector<SceneCell> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back({{r[0], r[1], r[2]}, r[3]});
  return out;
}

}  // namespace

void init_grasp_confirmer(py::module_& m) {
  py::class_<LockedGraspConfirmer>(m, "GraspConfirmer",
                                   "Confirms a workspace-model answer in a scene: IK from the model's own "
                                   "configuration, collision-checked (GraspConfirmer).")
      .def(py::init<std::shared_ptr<const ArmModel>, std::shared_ptr<const WorkspaceModel>, IkOptions>(),
           py::arg("arm"), py::arg("model"), py::arg("options") = IkOptions{})
      .def(
          "confirm",
          [](LockedGraspConfirmer& s, int kind, const Eigen::Vector3i& d, int face,
             const std::vector<std::array<int, 4>>& cells, int grasped_tag) -> py::object {
            const std::vector<SceneCell> scene = cells_from_rows(cells);
            std::optional<Eigen::VectorXd> q;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(s.mutex);
              q = s.confirmer.confirm(kind, d, face, scene, grasped_tag);
            }
            if (!q) return py::none();
            return py::cast(*q);
          },
          py::arg("kind"), py::arg("d"), py::arg("face"), py::arg("cells"), py::arg("grasped_tag") = kNoTag,
          "Joints (dof,) grasping face 0..5 of the module at cell offset d (3,) from pose kind 0..63 "
          "(base cell at the origin), clear of the module-sized boxes cells: rows (x, y, z, tag) "
          "(relative to the base cell; the tool may touch those tagged grasped_tag); None if none.");
}

}  // namespace kin_core::bindings
