#include <tuple>

#include "bindings.hpp"
#include "kin_core/module_boxes.hpp"

namespace kin_core::bindings {

void init_module_boxes(py::module_& m) {
  m.def("motion_radius_cells", &motion_radius_cells, py::arg("arm"), py::arg("edge"),
        "Radius (cells) within which a module may meet the arm or a module it holds, from a base in the base cell.");
  m.def(
      "add_module_boxes",
      [](CollisionScene& scene, const CellOccupancy& occupancy, const Eigen::Vector3i& base_cell, double edge,
         int exclude, double radius_cells) {
        std::vector<std::tuple<int, int, int>> rows;
        for (const ModuleBox& b : add_module_boxes(scene, occupancy, base_cell, edge, exclude, radius_cells)) {
          rows.emplace_back(b.box_id, b.module, b.face);
        }
        return rows;
      },
      py::arg("scene"), py::arg("occupancy"), py::arg("base_cell"), py::arg("edge"), py::arg("exclude") = -1,
      py::arg("radius_cells") = 0.0,
      "Adds to scene every module of occupancy within radius_cells (<= 0: motion_radius_cells) of base_cell (3,) "
      "but exclude: its cube and a keep-out cube in front of each payload face, tagged with the module's id, "
      "centred at edge * (cell - base_cell). Returns rows (box id, module id, face: -1 for the cube).");
}

}  // namespace kin_core::bindings
