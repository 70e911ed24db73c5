#include "kin_core/workspace_model.hpp"

#include <algorithm>
#include <tuple>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

// Face index after Rx(180 deg): +-x stay, +-y and +-z swap sign.
constexpr int kMirrorFace[kFaces] = {0, 1, 3, 2, 5, 4};

bool better(const PoseCandidate& a, const PoseCandidate& b) {
  if (a.quality != b.quality) return a.quality > b.quality;
  if (a.pose.kind() != b.pose.kind()) return a.pose.kind() < b.pose.kind();
  return std::make_tuple(a.pose.cell.x(), a.pose.cell.y(), a.pose.cell.z()) <
         std::make_tuple(b.pose.cell.x(), b.pose.cell.y(), b.pose.cell.z());
}

}  // namespace

WorkspaceModel::WorkspaceModel(double edge, int radius, std::vector<float> classes, std::vector<float> joints,
                               int dof)
    : edge_(edge),
      radius_(radius),
      side_(2 * radius + 1),
      classes_(std::move(classes)),
      joints_(std::move(joints)),
      dof_(dof) {
  if (!(edge > 0)) throw InputError("edge: must be > 0");
  if (radius < 1 || radius > 32) throw InputError("radius: expected 1..32, got " + std::to_string(radius));
  const long per_kind = static_cast<long>(side_) * side_ * side_ * kFaces;
  require_size("workspace classes table length", kComputedClasses * per_kind, static_cast<long>(classes_.size()));
  table_.assign(static_cast<std::size_t>(kPoseKinds * per_kind), -1.0f);
  // Row of each reachable computed entry in joints_, in the order of classes_.
  std::vector<int> class_row(classes_.size(), -1);
  int rows = 0;
  for (std::size_t i = 0; i < classes_.size(); ++i) {
    if (classes_[i] >= 0) class_row[i] = rows++;
  }
  if (dof_ < 0 || (dof_ > 0 && static_cast<long>(joints_.size()) != static_cast<long>(rows) * dof_) ||
      (dof_ == 0 && !joints_.empty())) {
    throw InputError("workspace joints table length: expected " + std::to_string(static_cast<long>(rows) * dof_) +
                     " (" + std::to_string(rows) + " reachable entries x " + std::to_string(dof_) +
                     " joints), got " + std::to_string(joints_.size()));
  }
  joint_row_.assign(table_.size(), -1);
  for (int o = 0; o < kOffsets; ++o) {
    const Eigen::Vector3i ov = offset_vector(o);
    for (int n = 0; n < kOrientations; ++n) {
      const int cls = o * 4 + n % 4;
      const float* src = classes_.data() + cls * per_kind;
      for (int dz = -radius; dz <= radius; ++dz)
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx)
            for (int f = 0; f < kFaces; ++f) {
              Eigen::Vector3i d(dx, dy, dz);
              int face = f;
              if (n >= 4) {  // the class n - 4 turned by Rx(180 deg)
                d = Eigen::Vector3i(dx, ov.y() - dy, ov.z() - dz);
                face = kMirrorFace[f];
                if ((d.array().abs() > radius).any()) continue;
              }
              const long s = cell_face_index(d, face, radius);
              const auto at = static_cast<std::size_t>(index(o * kOrientations + n, {dx, dy, dz}, f));
              table_[at] = src[s];
              joint_row_[at] = class_row[static_cast<std::size_t>(cls * per_kind + s)];
            }
    }
  }
  inverse_.resize(kFaces);
  for (int k = 0; k < kPoseKinds; ++k)
    for (int dz = -radius; dz <= radius; ++dz)
      for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx)
          for (int f = 0; f < kFaces; ++f) {
            const float q = quality(k, {dx, dy, dz}, f);
            if (q >= 0) inverse_[f].push_back({Eigen::Vector3i(-dx, -dy, -dz), k, q});
          }
  for (auto& list : inverse_) {
    std::sort(list.begin(), list.end(), [](const InverseEntry& a, const InverseEntry& b) {
      if (a.quality != b.quality) return a.quality > b.quality;
      if (a.kind != b.kind) return a.kind < b.kind;
      return std::make_tuple(a.base_minus_module.x(), a.base_minus_module.y(), a.base_minus_module.z()) <
             std::make_tuple(b.base_minus_module.x(), b.base_minus_module.y(), b.base_minus_module.z());
    });
  }
}

long WorkspaceModel::index(int kind, const Eigen::Vector3i& d, int face) const {
  const long per_kind = static_cast<long>(side_) * side_ * side_ * kFaces;
  return kind * per_kind + cell_face_index(d, face, radius_);
}

float WorkspaceModel::quality(int kind, const Eigen::Vector3i& d, int face) const {
  if (kind < 0 || kind >= kPoseKinds || face < 0 || face >= kFaces) return -1.0f;
  if ((d.array().abs() > radius_).any()) return -1.0f;
  return table_[static_cast<std::size_t>(index(kind, d, face))];
}

Eigen::VectorXd WorkspaceModel::seed_joints(int kind, const Eigen::Vector3i& d, int face) const {
  if (dof_ == 0 || quality(kind, d, face) < 0) return {};
  const int row = joint_row_[static_cast<std::size_t>(index(kind, d, face))];
  if (row < 0) return {};
  return Eigen::Map<const Eigen::VectorXf>(joints_.data() + static_cast<std::size_t>(row) * dof_, dof_).cast<double>();
}

bool WorkspaceModel::reaches(const ServicerPose& pose, const FaceTarget& target) const {
  check_pose(pose);
  return quality(pose.kind(), target.cell - pose.cell, target.face) >= 0;
}

std::vector<PoseCandidate> WorkspaceModel::poses_reaching(const FaceTarget& target) const {
  face_direction(target.face);  // validates
  std::vector<PoseCandidate> out;
  out.reserve(inverse_[static_cast<std::size_t>(target.face)].size());
  for (const InverseEntry& e : inverse_[static_cast<std::size_t>(target.face)]) {
    out.push_back({ServicerPose{target.cell + e.base_minus_module, e.kind / kOrientations,
                                e.kind % kOrientations},
                   e.quality});
  }
  return out;
}

std::vector<PoseCandidate> WorkspaceModel::poses_reaching_all(const std::vector<FaceTarget>& targets) const {
  if (targets.empty()) throw InputError("targets: expected at least one");
  // The intersection of the targets' pose sets: the poses reaching the first target (the
  // inverse list, already in rating order) that the forward table says reach the others too.
  // A lookup per pose and target, with no grid to allocate: the planner asks this often.
  std::vector<PoseCandidate> out = poses_reaching(targets.front());
  if (targets.size() == 1) return out;
  std::size_t kept = 0;
  for (const PoseCandidate& c : out) {
    float worst = c.quality;
    for (std::size_t i = 1; i < targets.size() && worst >= 0; ++i) {
      worst = std::min(worst, quality(c.pose.kind(), targets[i].cell - c.pose.cell, targets[i].face));
    }
    if (worst >= 0) out[kept++] = {c.pose, worst};
  }
  out.resize(kept);
  std::sort(out.begin(), out.end(), better);
  return out;
}

bool WorkspaceModel::any_pose_reaches_all(const std::vector<FaceTarget>& targets) const {
  if (targets.empty()) throw InputError("targets: expected at least one");
  face_direction(targets.front().face);  // validates
  for (const InverseEntry& e : inverse_[static_cast<std::size_t>(targets.front().face)]) {
    const Eigen::Vector3i base = targets.front().cell + e.base_minus_module;
    bool all = true;
    for (std::size_t i = 1; i < targets.size() && all; ++i) {
      all = quality(e.kind, targets[i].cell - base, targets[i].face) >= 0;
    }
    if (all) return true;
  }
  return false;
}

std::vector<ReachableFace> WorkspaceModel::faces_reachable(const ServicerPose& pose) const {
  check_pose(pose);
  std::vector<ReachableFace> out;
  for (int dz = -radius_; dz <= radius_; ++dz)
    for (int dy = -radius_; dy <= radius_; ++dy)
      for (int dx = -radius_; dx <= radius_; ++dx)
        for (int f = 0; f < kFaces; ++f) {
          const float q = quality(pose.kind(), {dx, dy, dz}, f);
          if (q >= 0) out.push_back({FaceTarget{pose.cell + Eigen::Vector3i(dx, dy, dz), f}, q});
        }
  return out;
}

long WorkspaceModel::reachable_entries() const {
  return static_cast<long>(std::count_if(table_.begin(), table_.end(), [](float q) { return q >= 0; }));
}

}  // namespace kin_core
