#include "kin_core/grasp_confirmer.hpp"

#include <cmath>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

// `target` turned about its own z axis so that its x axis matches `reached`'s: the roll about
// the face normal is free, so IK keeps the roll of the configuration it starts from.
Eigen::Isometry3d with_roll_of(const Eigen::Isometry3d& target, const Eigen::Isometry3d& reached) {
  const Eigen::Vector3d x = reached.linear().col(0);
  const double roll = std::atan2(x.dot(target.linear().col(1)), x.dot(target.linear().col(0)));
  return target * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
}

}  // namespace

IkResult solve_in_scene(IkSolverPosLmaJl& solver, const ElbowSwivelCheck& swivel, const CollisionScene& scene,
                        const Eigen::Isometry3d& base, const Eigen::Isometry3d& target,
                        const Eigen::VectorXd& seed, int grasped_tag) {
  return solver.solve(
      target, seed, [&](const Eigen::VectorXd& q) { return scene.is_collision_free(base, q, grasped_tag); },
      [&] { return !swivel.always_collides(scene, base, target, grasped_tag); });
}

GraspConfirmer::GraspConfirmer(std::shared_ptr<const ArmModel> arm, std::shared_ptr<const WorkspaceModel> model,
                               IkOptions options)
    : arm_(std::move(arm)), model_(std::move(model)), solver_(arm_, options), swivel_(arm_), scene_(arm_) {
  for (int kind = 0; kind < kPoseKinds; ++kind) {
    bases_[static_cast<std::size_t>(kind)] =
        base_transform(ServicerPose{{0, 0, 0}, kind / kOrientations, kind % kOrientations}, model_->edge());
  }
}

void GraspConfirmer::fill_scene(const std::vector<SceneCell>& cells) {
  // Every box is a module-sized cube, so the boxes of the last call are moved and retagged
  // rather than made anew (which cost a microsecond per box in allocations).
  const double edge = model_->edge();
  while (box_ids_.size() > cells.size()) {
    scene_.remove_box(box_ids_.back());
    box_ids_.pop_back();
  }
  std::vector<CollisionScene::BoxMove> moves;
  moves.reserve(box_ids_.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Eigen::Vector3d center = edge * cells[i].cell.cast<double>();
    if (i < box_ids_.size()) {
      moves.push_back({box_ids_[i], center, cells[i].tag});
    } else {
      box_ids_.push_back(scene_.add_box(center, Eigen::Vector3d::Constant(edge), cells[i].tag));
    }
  }
  scene_.move_boxes(moves);
}

std::optional<Eigen::VectorXd> GraspConfirmer::confirm(int kind, const Eigen::Vector3i& d, int face,
                                                       const std::vector<SceneCell>& cells, int grasped_tag) {
  if (kind < 0 || kind >= kPoseKinds) throw InputError("kind: expected 0..63, got " + std::to_string(kind));
  const double edge = model_->edge();
  const Eigen::Isometry3d& base = bases_[static_cast<std::size_t>(kind)];
  fill_scene(cells);
  Eigen::Isometry3d target = base.inverse() * face_target(d, face, edge);
  Eigen::VectorXd seed = model_->seed_joints(kind, d, face);
  if (seed.size() == 0) {
    seed = 0.5 * (arm_->lower() + arm_->upper());
  } else {
    target = with_roll_of(target, arm_->forward(seed));
  }
  const IkResult r = solve_in_scene(solver_, swivel_, scene_, base, target, seed, grasped_tag);
  if (!r.success) return std::nullopt;
  return r.q;
}

}  // namespace kin_core
