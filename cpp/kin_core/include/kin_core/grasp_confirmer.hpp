// The second half of a reachability question (paper section 4): the workspace model says a
// servicer pose reaches a module face in free space; this confirms it in the current scene,
// by IK started at the configuration the model's build found, collision-checked.
//
// Why in C++: the planner asks this dozens of times per plan. Building the scene, the target
// and the seed here costs microseconds; in Python it cost more than the IK itself.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/cell_occupancy.hpp"
#include "kin_core/collision_scene.hpp"
#include "kin_core/elbow_swivel_check.hpp"
#include "kin_core/elbow_swivel_turn.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/workspace_model.hpp"

namespace kin_core {

/// A module-sized box of the scene: its cell relative to the base cell, and its tag.
struct SceneCell {
  Eigen::Vector3i cell{0, 0, 0};
  int tag = kNoTag;
};

/// IK for `target` (base frame) whose solution must be collision-free in `scene` with the
/// arm mounted at `base` (the tool may touch boxes tagged `grasped_tag`): the attempt from
/// `seed`, then, unless `swivel` proves every configuration collides, the solver's restarts.
IkResult solve_in_scene(IkSolverPosLmaJl& solver, const ElbowSwivelCheck& swivel, const CollisionScene& scene,
                        const Eigen::Isometry3d& base, const Eigen::Isometry3d& target,
                        const Eigen::VectorXd& seed, int grasped_tag);

/// One per thread (it owns an IK solver, which is not thread-safe).
class GraspConfirmer {
 public:
  /// `options.max_restarts` are the random restarts tried when the model's configuration
  /// collides and so does each of kSwivelTurns turns of its elbow (ElbowSwivelTurn), unless
  /// ElbowSwivelCheck proves every configuration does.
  GraspConfirmer(std::shared_ptr<const ArmModel> arm, std::shared_ptr<const WorkspaceModel> model,
                 IkOptions options = {});

  /// Joints (radians) grasping face `face` of the module at cell offset `d` from a servicer
  /// pose of kind `kind` whose base cell is the origin, with the arm clear of `cells` (one
  /// module-sized box each; the tool may touch those tagged `grasped_tag`); nothing when no
  /// such configuration was found.
  std::optional<Eigen::VectorXd> confirm(int kind, const Eigen::Vector3i& d, int face,
                                         const std::vector<SceneCell>& cells, int grasped_tag);

  /// Tags of the boxes of `scene_near`: the module to grasp, the other modules. The cells in
  /// front of payloads are tagged kNoTag.
  static constexpr int kGraspedTag = 1;
  static constexpr int kModuleTag = 0;

  /// The scene around a servicer pose whose base cell is `base_cell`, relative to it (in
  /// cell order): every module of `occupancy` whose centre lies within the arm's reach plus
  /// a half cell diagonal of the base cell's centre, but `exclude`, is a box, tagged
  /// kGraspedTag in `target_cell` (where the carried module goes, if that cell is empty)
  /// and kModuleTag elsewhere; each of its payloads keeps the cell in front clear.
  std::vector<SceneCell> scene_near(const CellOccupancy& occupancy, const Eigen::Vector3i& base_cell,
                                    const Eigen::Vector3i& target_cell, int exclude = -1) const;

  /// `confirm(kind, d, face, cells, kGraspedTag)`, its answer kept per problem (kind, d, face,
  /// cells), so the same problem anywhere on the client costs a lookup. With the cells of
  /// `scene_near(occupancy, base_cell, target_cell, exclude)` (`exclude`: the carried module,
  /// at the cell it came from) and d = target_cell - base_cell, it says whether the pose of
  /// kind `kind` at `base_cell` grasps face `face` of the module at `target_cell` in the
  /// current scene (the binding's confirm_near: scene read with the GIL held, IK without).
  std::optional<Eigen::VectorXd> confirm_memoised(int kind, const Eigen::Vector3i& d, int face,
                                                  const std::vector<SceneCell>& cells);

  /// True when the tool, grasping face `face` of the module at `target_cell`, lies deep in a
  /// box of the scene (as `scene_near` makes it, `exclude` left out): a module other than
  /// the one grasped, or the cell in front of a payload. The tool's place
  /// is fixed by the target alone (its capsule lies on the gripper's axis, about which the
  /// roll is free), so then `confirm_memoised` says no from every servicer pose, and Get
  /// Servicer Position can say so without asking one.
  bool tool_blocked(const CellOccupancy& occupancy, const Eigen::Vector3i& target_cell, int face,
                    int exclude = -1) const;

  /// The cells the servicer body of a pose of kind `kind` occupies (invariant 1 of
  /// docs/domain.md), relative to the base cell, in cell order: those whose cube the body's
  /// bounding box reaches into by more than kContactTolerance (a body flush with a cube's
  /// face touches it and does not occupy it, as for CollisionScene's boxes).
  const std::vector<Eigen::Vector3i>& body_cells(int kind) const;

  /// True when no module of `occupancy` stands in a cell the servicer body of a pose of
  /// kind `kind` at `base_cell` occupies (`body_cells`).
  bool body_fits(const CellOccupancy& occupancy, int kind, const Eigen::Vector3i& base_cell) const;

  /// Servicer poses as the workspace model ranks them: rows (x, y, z, offset, orientation),
  /// the base cell relative to an origin cell (WorkspaceModel::poses_reaching_all's layout).
  using PoseRows = Eigen::Matrix<int, Eigen::Dynamic, 5, Eigen::RowMajor>;

  /// `body_fits` for each row of `rows`: the pose of kind 8 * offset + orientation whose base
  /// cell is `origin` + (x, y, z). Get Servicer Position filters whole workspace answers (a
  /// thousand poses and more) by it: one call per answer, not one per pose. Throws
  /// InputError naming the row on an offset or orientation beyond 0..7, or a cell beyond
  /// kMaxCoordinate.
  Eigen::Array<bool, Eigen::Dynamic, 1> body_fits_rows(const CellOccupancy& occupancy,
                                                       const Eigen::Ref<const PoseRows>& rows,
                                                       const Eigen::Vector3i& origin) const;

  /// The radius (cells, from the base cell's centre) within which scene_near takes modules.
  double near_cells() const { return near_cells_; }
  /// How far (cells, on each axis) from a base cell scene_near and body_fits look: what a
  /// partial copy of the occupancy must hold around a base cell.
  int reach_cells() const { return reach_cells_; }

 private:
  void fill_scene(const std::vector<SceneCell>& cells);
  /// The boxes of `cells` as the scene checks them (CollisionScene::bounds, in the same
  /// order), made without the scene.
  std::vector<CollisionScene::Bounds> bounds_of(const std::vector<SceneCell>& cells) const;
  /// True when the tool's capsule, which the gripper frame `gripper` (client frame) alone
  /// places, lies more than kToolMargin deep in one of `boxes` it may not touch (all but
  /// those tagged `grasped_tag`): then every configuration that reaches the target collides
  /// (CollisionScene::is_collision_free checks that capsule against those boxes), and
  /// neither the scene nor IK is needed to say no.
  bool tool_walled_in(const Eigen::Isometry3d& gripper, const std::vector<CollisionScene::Bounds>& boxes,
                      int grasped_tag) const;

  /// The tool's capsule in the gripper frame (it is rigid there), if the arm has one.
  struct ToolCapsule {
    Eigen::Vector3d a;
    Eigen::Vector3d b;
    double radius = 0.0;
  };
  /// How deep the tool must lie in a box for tool_walled_in: far more than an IK solution
  /// within its tolerances (1e-5 m, 1e-4 rad) moves the capsule, so the answer is the one the
  /// collision check of any such solution gives.
  static constexpr double kToolMargin = 1e-3;

  std::shared_ptr<const ArmModel> arm_;
  std::shared_ptr<const WorkspaceModel> model_;
  IkSolverPosLmaJl solver_;
  ElbowSwivelCheck swivel_;
  ElbowSwivelTurn turn_;
  CollisionScene scene_;       // refilled on every call: its boxes and link shapes are kept
  std::vector<int> box_ids_;   // the boxes of the last call
  std::array<Eigen::Isometry3d, kPoseKinds> bases_;  // base frame of each kind at cell 0
  std::optional<ToolCapsule> tool_;
  std::array<std::vector<Eigen::Vector3i>, kPoseKinds> body_cells_;
  double near_cells_ = 0.0;  // scene_near's radius, in cells
  int reach_cells_ = 0;
  /// Turns of the elbow (radians) tried, in order, when the model's configuration collides.
  static constexpr std::array<double, 7> kSwivelTurns{M_PI / 4, -M_PI / 4, M_PI / 2, -M_PI / 2,
                                                      3 * M_PI / 4, -3 * M_PI / 4, M_PI};
  static constexpr std::size_t kAnswersKept = 1 << 16;  // then confirm_memoised starts afresh
  std::map<std::vector<int>, std::optional<Eigen::VectorXd>> answers_;  // of confirm_memoised
};

}  // namespace kin_core
