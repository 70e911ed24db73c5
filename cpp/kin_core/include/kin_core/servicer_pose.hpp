// The client grid and the discrete servicer poses (paper section 5; docs/servicer_poses.md).
//
// Client space: cubic cells of edge `edge` (metres); cell c has its centre at edge * c. A
// module face is one of six world directions, indexed 0..5 = +x, -x, +y, -y, +z, -z. The
// gripper frame that grasps face f of the module in cell c sits on the face centre with its
// z axis pointing into the module (roll about z is free: the last joint turns it).
//
// Servicer space: the arm's base sits at edge * (cell + offset / 2) with offset in {0,1}^3,
// index o = ox + 2 oy + 4 oz (8 offsets), and turned by R_n = Rx(n * 45 deg), n = 0..7 (base z
// up for n = 0, towards -y for n = 2, down for n = 4). Turning about the base's own z axis is
// not part of the pose: the first joint makes reachability symmetric about it.
//
// Pose kinds: k = 8 o + n (0..63) names one (offset, orientation) pair; it is also the bit of
// a cell's pose set in PoseGrid. Classes: the 32 kinds with n < 4 are computed by IK; a kind
// with n >= 4 is the class n - 4 turned by Rx(180 deg), a rotation of the cube grid, so its
// table follows exactly (WorkspaceModel derives it).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace kin_core {

constexpr int kFaces = 6;
constexpr int kOffsets = 8;
constexpr int kOrientations = 8;
constexpr int kPoseKinds = kOffsets * kOrientations;  // 64: one bit each in a std::uint64_t
constexpr int kComputedClasses = kOffsets * kOrientations / 2;  // 32

/// World direction of face index f (0..5 = +x, -x, +y, -y, +z, -z).
Eigen::Vector3i face_direction(int face);
/// The half-cell offset vector (0/1 entries) of offset index o.
Eigen::Vector3i offset_vector(int offset);

/// A discrete servicer pose: base cell, half-cell offset index 0..7, orientation index 0..7.
struct ServicerPose {
  Eigen::Vector3i cell{0, 0, 0};
  int offset = 0;
  int orientation = 0;
  int kind() const { return offset * kOrientations + orientation; }
  bool operator==(const ServicerPose& o) const {
    return cell == o.cell && offset == o.offset && orientation == o.orientation;
  }
};

/// Throws InputError unless offset and orientation are in 0..7.
void check_pose(const ServicerPose& pose);
/// The arm base frame of `pose` in the client frame.
Eigen::Isometry3d base_transform(const ServicerPose& pose, double edge);
/// The gripper frame that grasps face `face` of the module in `cell` (client frame).
Eigen::Isometry3d face_target(const Eigen::Vector3i& cell, int face, double edge);

}  // namespace kin_core
