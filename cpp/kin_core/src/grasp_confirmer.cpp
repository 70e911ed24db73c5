#include "kin_core/grasp_confirmer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "kin_core/errors.hpp"
#include "kin_core/servicer_pose.hpp"

namespace kin_core {
namespace {

// `target` turned about its own z axis so that its x axis matches `reached`'s: the roll about
// the face normal is free, so IK keeps the roll of the configuration it starts from.
Eigen::Isometry3d with_roll_of(const Eigen::Isometry3d& target, const Eigen::Isometry3d& reached) {
  const Eigen::Vector3d x = reached.linear().col(0);
  const double roll = std::atan2(x.dot(target.linear().col(1)), x.dot(target.linear().col(0)));
  return target * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
}

// Cells (of edge `edge`, cell c centred at edge * c) that the box `body` (base frame) mounted
// at `base` occupies: those its axis-aligned bounds in the client frame reach into by more
// than kContactTolerance.
std::vector<Eigen::Vector3i> cells_occupied(const BoxDescription& body, const Eigen::Isometry3d& base,
                                            double edge) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d sign((corner & 4) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 1) ? 1 : -1);
    const Eigen::Vector3d p = base * (body.center + 0.5 * sign.cwiseProduct(body.size));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Cell c spans [edge * (c - 1/2), edge * (c + 1/2)]: the first cell the box reaches into by
  // more than the tolerance, and the last (both ends alike: exactly the tolerance is not more).
  const auto first = [edge](double v) { return static_cast<int>(std::floor((v + kContactTolerance) / edge + 0.5)); };
  const auto last = [edge](double v) { return static_cast<int>(std::ceil((v - kContactTolerance) / edge + 0.5)) - 1; };
  const Eigen::Vector3i a = lo.array().unaryExpr(first);
  const Eigen::Vector3i b = hi.array().unaryExpr(last);
  std::vector<Eigen::Vector3i> out;
  for (int i = a.x(); i <= b.x(); ++i)
    for (int j = a.y(); j <= b.y(); ++j)
      for (int k = a.z(); k <= b.z(); ++k) out.emplace_back(i, j, k);
  return out;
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
    : arm_(std::move(arm)),
      model_(std::move(model)),
      solver_(arm_, options),
      swivel_(arm_),
      turn_(arm_),
      scene_(arm_, CollisionScene::BroadPhase::kList),
      // A module can touch the arm only if its centre is within reach of the base, plus
      // half a cube's diagonal; the base lies anywhere in its cell (half a cell more).
      near_cells_(arm_->reach() / model_->edge() + std::sqrt(3.0) / 2 + 0.5) {
  for (int kind = 0; kind < kPoseKinds; ++kind) {
    const auto k = static_cast<std::size_t>(kind);
    bases_[k] = base_transform(ServicerPose{{0, 0, 0}, kind / kOrientations, kind % kOrientations}, model_->edge());
    body_cells_[k] = cells_occupied(arm_->description().servicer_body, bases_[k], model_->edge());
  }
  const std::vector<int>& segments = arm_->capsule_segments();
  if (!segments.empty() && segments.back() == arm_->dof()) {  // the last capsule is the tool's
    Eigen::Isometry3d gripper;
    const LinkCapsule c = arm_->capsules(Eigen::VectorXd::Zero(arm_->dof()), gripper).back();
    tool_ = ToolCapsule{gripper.inverse() * c.a, gripper.inverse() * c.b, c.radius};
  }
  reach_cells_ = static_cast<int>(std::ceil(near_cells_));
  for (const auto& cells : body_cells_) {
    for (const Eigen::Vector3i& c : cells) reach_cells_ = std::max(reach_cells_, c.cwiseAbs().maxCoeff());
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
  Eigen::Isometry3d target = base.inverse() * face_target(d, face, edge);
  Eigen::VectorXd seed = model_->seed_joints(kind, d, face);
  if (seed.size() == 0) {
    seed = 0.5 * (arm_->lower() + arm_->upper());
  } else {
    target = with_roll_of(target, arm_->forward(seed));
  }
  // Two proofs that every configuration collides, before the scene is filled and IK runs:
  // most refusals on a large client end here (on the slowest random task, 2,413 of 2,493:
  // 863 by the tool, 1,550 by the swivel circle), and the proofs are the answer IK +
  // collision would give.
  const std::vector<CollisionScene::Bounds> boxes = bounds_of(cells);
  if (tool_walled_in(base * target, boxes, grasped_tag)) return std::nullopt;
  if (swivel_.always_collides(boxes, base, target, grasped_tag)) return std::nullopt;
  fill_scene(cells);
  const auto free = [&](const Eigen::VectorXd& q) { return scene_.is_collision_free(base, q, grasped_tag); };
  // The model's configuration reaches the target. If it collides, the same configuration
  // with its elbow turned may not, and a turn costs far less than an IK restart from a
  // random start (which also often converges into a collision).
  if (solver_.reaches(target, seed)) {
    if (free(seed)) return seed;
    for (const double angle : kSwivelTurns) {
      const std::optional<Eigen::VectorXd> q = turn_.turned(seed, angle);
      if (q && solver_.reaches(target, *q) && free(*q)) return q;
    }
  }
  // The swivel proof has failed already: the restarts are worth running without asking it.
  const IkResult r = solver_.solve(target, seed, free, [] { return true; });
  if (!r.success) return std::nullopt;
  return r.q;
}

std::vector<CollisionScene::Bounds> GraspConfirmer::bounds_of(const std::vector<SceneCell>& cells) const {
  const double edge = model_->edge();
  const Eigen::Vector3d half = 0.5 * shrunk_box_size(Eigen::Vector3d::Constant(edge));  // as the scene's boxes
  std::vector<CollisionScene::Bounds> out;
  out.reserve(cells.size());
  for (const SceneCell& c : cells) {
    const Eigen::Vector3d centre = edge * c.cell.cast<double>();
    out.push_back({Eigen::AlignedBox3d(centre - half, centre + half), c.tag});
  }
  return out;
}

bool GraspConfirmer::tool_walled_in(const Eigen::Isometry3d& gripper, const std::vector<CollisionScene::Bounds>& boxes,
                                    int grasped_tag) const {
  if (!tool_ || tool_->radius <= kToolMargin) return false;
  const Eigen::Vector3d a = gripper * tool_->a;
  const Eigen::Vector3d b = gripper * tool_->b;
  const double reach = tool_->radius - kToolMargin;
  // Only boxes that meet the capsule's axis bounds grown by `reach` can be that close to it.
  const Eigen::AlignedBox3d near(a.cwiseMin(b).array() - reach, a.cwiseMax(b).array() + reach);
  for (const CollisionScene::Bounds& box : boxes) {
    if (box.tag == grasped_tag && grasped_tag != kNoTag) continue;
    if (!near.intersects(box.box)) continue;
    if (segment_box_distance2(a, b, box.box) < reach * reach) return true;
  }
  return false;
}

bool GraspConfirmer::tool_blocked(const CellOccupancy& occupancy, const Eigen::Vector3i& target_cell, int face,
                                  int exclude) const {
  if (face < 0 || face >= kFaces) throw InputError("face: expected 0..5, got " + std::to_string(face));
  // Centred on the target cell, the scene holds every module the tool can touch (scene_near
  // takes every module the arm can), so its boxes are the ones every pose's scene puts near
  // the tool.
  const std::vector<SceneCell> cells = scene_near(occupancy, target_cell, target_cell, exclude);
  if (!tool_) return false;
  const Eigen::Isometry3d gripper = face_target(Eigen::Vector3i::Zero(), face, model_->edge());
  return tool_walled_in(gripper, bounds_of(cells), kGraspedTag);
}

const std::vector<Eigen::Vector3i>& GraspConfirmer::body_cells(int kind) const {
  if (kind < 0 || kind >= kPoseKinds) throw InputError("kind: expected 0..63, got " + std::to_string(kind));
  return body_cells_[static_cast<std::size_t>(kind)];
}

bool GraspConfirmer::body_fits(const CellOccupancy& occupancy, int kind, const Eigen::Vector3i& base_cell) const {
  CellOccupancy::check_cell(base_cell, "base_cell");  // far cells would overflow the boxes
  const std::vector<Eigen::Vector3i>& cells = body_cells(kind);
  return std::none_of(cells.begin(), cells.end(),
                      [&](const Eigen::Vector3i& d) { return occupancy.at(base_cell + d) != nullptr; });
}

Eigen::Array<bool, Eigen::Dynamic, 1> GraspConfirmer::body_fits_rows(const CellOccupancy& occupancy,
                                                                      const Eigen::Ref<const PoseRows>& rows,
                                                                      const Eigen::Vector3i& origin) const {
  CellOccupancy::check_cell(origin, "origin");
  Eigen::Array<bool, Eigen::Dynamic, 1> out(rows.rows());
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    const Eigen::Vector3i d = rows.row(i).head<3>().transpose();
    const int offset = rows(i, 3);
    const int orientation = rows(i, 4);
    // Checked here, so that the error names the row (its text is made only then): with
    // |origin| and |d| within kMaxCoordinate, origin + d cannot overflow.
    try {
      CellOccupancy::check_cell(d, "cell");
      check_pose(ServicerPose{d, offset, orientation});
    } catch (const InputError& e) {
      throw InputError("rows[" + std::to_string(i) + "]: " + e.what());
    }
    out(i) = body_fits(occupancy, offset * kOrientations + orientation, origin + d);
  }
  return out;
}

std::vector<SceneCell> GraspConfirmer::scene_near(const CellOccupancy& occupancy, const Eigen::Vector3i& base_cell,
                                                  const Eigen::Vector3i& target_cell, int exclude) const {
  CellOccupancy::check_cell(base_cell, "base_cell");  // far cells would overflow the boxes
  CellOccupancy::check_cell(target_cell, "target_cell");
  const int n = static_cast<int>(std::ceil(near_cells_));
  const double r2 = near_cells_ * near_cells_;
  const Eigen::Vector3i target = target_cell - base_cell;
  std::vector<SceneCell> out;
  out.reserve(256);
  bool target_taken = false;
  const auto take = [&](const CellOccupancy::Cell& cell, const CellOccupancy::Module& module) {
    const Eigen::Vector3i d = Eigen::Vector3i(cell[0], cell[1], cell[2]) - base_cell;
    if (module.id == exclude || d.squaredNorm() > r2) return;
    const bool grasped = d == target;
    target_taken = target_taken || grasped;
    out.push_back({d, grasped ? kGraspedTag : kModuleTag});
    for (int w = 0; w < kFaces; ++w) {
      if (module.payloads & (1u << w)) out.push_back({d + face_direction(w), kNoTag});
    }
  };
  // Row by row of x, each over the y of the disc within the radius: the cells in order.
  for (int dx = -n; dx <= n; ++dx) {
    const int dy = static_cast<int>(std::floor(std::sqrt(std::max(0.0, r2 - dx * dx))));
    const Eigen::Vector3i lo = base_cell + Eigen::Vector3i(dx, -dy, -n);
    const Eigen::Vector3i hi = base_cell + Eigen::Vector3i(dx, dy, n);
    occupancy.for_each_in_box(lo, hi, take);
  }
  if (!target_taken) out.push_back({target, kGraspedTag});  // the carried module, placed
  return out;
}

std::optional<Eigen::VectorXd> GraspConfirmer::confirm_memoised(int kind, const Eigen::Vector3i& d, int face,
                                                                const std::vector<SceneCell>& cells) {
  std::vector<int> problem{kind, d.x(), d.y(), d.z(), face};
  problem.reserve(problem.size() + 4 * cells.size());
  for (const SceneCell& c : cells) problem.insert(problem.end(), {c.cell.x(), c.cell.y(), c.cell.z(), c.tag});
  const auto known = answers_.find(problem);
  if (known != answers_.end()) return known->second;
  if (answers_.size() >= kAnswersKept) answers_.clear();
  std::optional<Eigen::VectorXd> q = confirm(kind, d, face, cells, kGraspedTag);
  answers_.emplace(std::move(problem), q);
  return q;
}

}  // namespace kin_core
