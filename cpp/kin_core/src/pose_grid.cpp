#include "kin_core/pose_grid.hpp"

#include <algorithm>

#include "kin_core/errors.hpp"

namespace kin_core {

PoseGrid::PoseGrid(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) : lo_(lo), hi_(hi) {
  if ((hi.array() < lo.array()).any()) throw InputError("pose grid: expected lo <= hi on every axis");
  dims_ = hi - lo + Eigen::Vector3i::Ones();
  const long n = static_cast<long>(dims_.x()) * dims_.y() * dims_.z();
  if (n > 200'000'000L) throw InputError("pose grid: more than 2e8 cells");
  bits_.assign(static_cast<std::size_t>(n), 0);
}

PoseGrid PoseGrid::reaching(const WorkspaceModel& model, const FaceTarget& target) {
  const Eigen::Vector3i r = Eigen::Vector3i::Constant(model.radius());
  PoseGrid grid(target.cell - r, target.cell + r);
  grid.add_reaching(model, target);
  return grid;
}

bool PoseGrid::contains(const Eigen::Vector3i& cell) const {
  return (cell.array() >= lo_.array()).all() && (cell.array() <= hi_.array()).all();
}

long PoseGrid::index(const Eigen::Vector3i& cell) const {
  const Eigen::Vector3i c = cell - lo_;
  return (static_cast<long>(c.z()) * dims_.y() + c.y()) * dims_.x() + c.x();
}

std::uint64_t PoseGrid::bits(const Eigen::Vector3i& cell) const {
  return contains(cell) ? bits_[static_cast<std::size_t>(index(cell))] : 0;
}

void PoseGrid::set(const Eigen::Vector3i& cell, int kind) {
  if (kind < 0 || kind >= kPoseKinds) throw InputError("pose kind: expected 0..63");
  if (!contains(cell)) throw InputError("pose grid: cell outside the grid");
  bits_[static_cast<std::size_t>(index(cell))] |= std::uint64_t{1} << kind;
}

void PoseGrid::add_reaching(const WorkspaceModel& model, const FaceTarget& target) {
  for (const PoseCandidate& c : model.poses_reaching(target)) {
    if (contains(c.pose.cell)) bits_[static_cast<std::size_t>(index(c.pose.cell))] |= std::uint64_t{1} << c.pose.kind();
  }
}

void PoseGrid::intersect(const PoseGrid& other) {
  if (lo_ == other.lo_ && hi_ == other.hi_) {  // the common case: one loop the compiler vectorises
    const std::uint64_t* b = other.bits_.data();
    std::uint64_t* a = bits_.data();
    const std::size_t n = bits_.size();
    for (std::size_t i = 0; i < n; ++i) a[i] &= b[i];
    return;
  }
  for (int z = lo_.z(); z <= hi_.z(); ++z) {
    for (int y = lo_.y(); y <= hi_.y(); ++y) {
      std::uint64_t* row = bits_.data() + index({lo_.x(), y, z});
      const bool inside = z >= other.lo_.z() && z <= other.hi_.z() && y >= other.lo_.y() && y <= other.hi_.y();
      const int x0 = inside ? std::max(lo_.x(), other.lo_.x()) : hi_.x() + 1;
      const int x1 = inside ? std::min(hi_.x(), other.hi_.x()) : hi_.x();
      for (int x = lo_.x(); x <= hi_.x(); ++x) {
        std::uint64_t& w = row[x - lo_.x()];
        w = (x >= x0 && x <= x1) ? (w & other.bits_[static_cast<std::size_t>(other.index({x, y, z}))]) : 0;
      }
    }
  }
}

long PoseGrid::count() const {
  long n = 0;
  for (std::uint64_t w : bits_) n += __builtin_popcountll(w);
  return n;
}

std::vector<ServicerPose> PoseGrid::poses() const {
  std::vector<ServicerPose> out;
  for (int z = lo_.z(); z <= hi_.z(); ++z)
    for (int y = lo_.y(); y <= hi_.y(); ++y)
      for (int x = lo_.x(); x <= hi_.x(); ++x) {
        std::uint64_t w = bits_[static_cast<std::size_t>(index({x, y, z}))];
        while (w) {
          const int k = __builtin_ctzll(w);
          w &= w - 1;
          out.push_back({Eigen::Vector3i(x, y, z), k / kOrientations, k % kOrientations});
        }
      }
  return out;
}

}  // namespace kin_core
