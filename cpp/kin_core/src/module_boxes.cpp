#include "kin_core/module_boxes.hpp"

#include <cmath>

#include "kin_core/errors.hpp"
#include "kin_core/servicer_pose.hpp"

namespace kin_core {

double motion_radius_cells(const ArmModel& arm, double edge) {
  if (!std::isfinite(edge) || edge <= 0) throw InputError("edge: expected a positive length (metres)");
  const double half_diagonal = std::sqrt(3.0) / 2;
  return (arm.reach() + 2 * half_diagonal * edge) / edge + half_diagonal + 0.5;
}

std::vector<ModuleBox> add_module_boxes(CollisionScene& scene, const CellOccupancy& occupancy,
                                        const Eigen::Vector3i& base_cell, double edge, int exclude,
                                        double radius_cells) {
  CellOccupancy::check_cell(base_cell, "base_cell");
  const double radius = radius_cells > 0 ? radius_cells : motion_radius_cells(scene.arm(), edge);
  if (!std::isfinite(radius) || radius > CellOccupancy::kMaxCoordinate) {
    throw InputError("radius_cells: expected a finite radius");
  }
  if (!std::isfinite(edge) || edge <= 0) throw InputError("edge: expected a positive length (metres)");
  const int n = static_cast<int>(std::ceil(radius));
  const Eigen::Vector3d size = Eigen::Vector3d::Constant(edge);
  std::vector<ModuleBox> out;
  for (const auto& [cell, module] : occupancy.in_box(base_cell.array() - n, base_cell.array() + n)) {
    const Eigen::Vector3i d = Eigen::Vector3i(cell[0], cell[1], cell[2]) - base_cell;
    if (module.id == exclude || d.cast<double>().squaredNorm() > radius * radius) continue;
    out.push_back({scene.add_box(edge * d.cast<double>(), size, module.id), module.id, -1});
    for (int w = 0; w < kFaces; ++w) {
      if (!(module.payloads & (1u << w))) continue;
      const Eigen::Vector3i front = d + face_direction(w);
      out.push_back({scene.add_box(edge * front.cast<double>(), size, module.id), module.id, w});
    }
  }
  return out;
}

}  // namespace kin_core
