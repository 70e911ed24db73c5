#include "kin_core/servicer_pose.hpp"

#include <cmath>
#include <string>

#include "kin_core/errors.hpp"

namespace kin_core {

Eigen::Vector3i face_direction(int face) {
  if (face < 0 || face >= kFaces) throw InputError("face: expected 0..5, got " + std::to_string(face));
  Eigen::Vector3i d = Eigen::Vector3i::Zero();
  d(face / 2) = face % 2 == 0 ? 1 : -1;
  return d;
}

Eigen::Vector3i offset_vector(int offset) {
  return Eigen::Vector3i(offset & 1, (offset >> 1) & 1, (offset >> 2) & 1);
}

void check_pose(const ServicerPose& pose) {
  if (pose.offset < 0 || pose.offset >= kOffsets) {
    throw InputError("servicer pose offset: expected 0..7, got " + std::to_string(pose.offset));
  }
  if (pose.orientation < 0 || pose.orientation >= kOrientations) {
    throw InputError("servicer pose orientation: expected 0..7, got " + std::to_string(pose.orientation));
  }
}

Eigen::Isometry3d base_transform(const ServicerPose& pose, double edge) {
  check_pose(pose);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = edge * (pose.cell.cast<double>() + 0.5 * offset_vector(pose.offset).cast<double>());
  t.linear() = Eigen::AngleAxisd(pose.orientation * M_PI / 4.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return t;
}

Eigen::Isometry3d face_target(const Eigen::Vector3i& cell, int face, double edge) {
  const Eigen::Vector3d n = face_direction(face).cast<double>();
  const Eigen::Vector3d z = -n;
  // A fixed perpendicular x axis: roll about z is free, any choice is as good.
  const Eigen::Vector3d helper = face / 2 == 0 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = z.cross(x);
  t.linear().col(2) = z;
  t.translation() = edge * (cell.cast<double>() + 0.5 * n);
  return t;
}

}  // namespace kin_core
