// The scene of an arm motion, read from the planner's CellOccupancy: a box per module near the
// servicer, tagged with the module's id, so that a collision names the module it is with.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/cell_occupancy.hpp"
#include "kin_core/collision_scene.hpp"

namespace kin_core {

/// What one box of add_module_boxes stands for.
struct ModuleBox {
  int box_id = -1;  ///< the box in the scene
  int module = -1;  ///< the module's id, also the box's tag
  int face = -1;    ///< -1: the module's cube; 0..5: the keep-out over the cell in front of that payload face
};

/// The radius (cells) within which a module may meet the arm, or a module the arm holds, from
/// a base anywhere in the base cell: (the arm's reach + a module's diagonal) / edge, plus
/// half a cube's diagonal (module centre to corner) and half a cell (the base's offset).
double motion_radius_cells(const ArmModel& arm, double edge);

/// Adds to `scene` every module of `occupancy` whose centre lies within `radius_cells`
/// (<= 0: motion_radius_cells) of the centre of `base_cell`, but the module `exclude` (the one
/// held): its cube of edge `edge`, and a keep-out cube over the cell in front of each of its
/// payload faces, every box tagged with the module's id. Centres are relative to `base_cell`
/// (edge * (cell - base_cell)), as in GraspConfirmer's scenes: mount the arm at the
/// base_transform of the pose moved to cell 0. In cell order; returns what each box is.
std::vector<ModuleBox> add_module_boxes(CollisionScene& scene, const CellOccupancy& occupancy,
                                        const Eigen::Vector3i& base_cell, double edge, int exclude = -1,
                                        double radius_cells = 0.0);

}  // namespace kin_core
