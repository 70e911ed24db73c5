// Shared declarations of the binding files: one init_X per header of kin_core.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <string>
#include <vector>

#include "kin_core/errors.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/joint_path_checker.hpp"

namespace kin_core::bindings {

namespace py = pybind11;

/// A grid cell as the planner passes it (a tuple of three ints), read by pybind's sequence
/// caster: Eigen's caster makes a NumPy array of every such argument, which took a tenth of
/// the instructions of a large plan (three cells per confirmation).
using CellArg = std::array<int, 3>;
inline Eigen::Vector3i cell_of(const CellArg& c) { return {c[0], c[1], c[2]}; }

void init_arm_model(py::module_& m);
void init_ik(py::module_& m);
void init_collision_scene(py::module_& m);
void init_workspace(py::module_& m);
void init_grasp_confirmer(py::module_& m);
void init_joint_path_checker(py::module_& m);
void init_joint_path_planner(py::module_& m);
void init_module_boxes(py::module_& m);

/// A JointPathCheck with the names Python shows, in the checker's words (Python's JointPathCheck).
struct JointPathCheckView {
  JointPathCheck check;
  std::string part;         ///< "link e1", "grasped module 3", "joint a2"; "" when free
  std::string obstacle;     ///< "module 7", "servicer body", "link e1", "joint limits"; "" when free
  std::string description;  ///< JointPathChecker::describe
};

inline JointPathCheckView view_of(const JointPathChecker& checker, const JointPathCheck& r) {
  JointPathCheckView v{r, "", "", checker.describe(r)};
  if (r.outcome == JointPathCheck::Outcome::kCollision) {
    v.part = checker.part_name(r.collision);
    v.obstacle = checker.obstacle_name(r.collision);
  } else if (r.outcome == JointPathCheck::Outcome::kJointLimit) {
    v.part = "joint " + checker.arm().segment_name(r.joint);
    v.obstacle = "joint limits";
  }
  return v;
}

/// The shape of `a` as Python writes it: "(4, 2)", "(3,)", "()".
inline std::string shape_text(const py::array& a) {
  std::string out = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(a.shape(i));
  }
  return out + (a.ndim() == 1 ? ",)" : ")");
}

/// The error for an array of the wrong shape: "<what>: expected shape <expected>, got (4, 2)";
/// when the number of dimensions is wrong too, it says so: "got ndim 2, shape (4, 4)".
inline InputError shape_error(const py::array& a, const std::string& what, const std::string& expected,
                              int expected_ndim) {
  const std::string got =
      a.ndim() == expected_ndim ? shape_text(a) : "ndim " + std::to_string(a.ndim()) + ", shape " + shape_text(a);
  return InputError(what + ": expected shape " + expected + ", got " + got);
}

/// Checks an (N, 4, 4) float array and returns its N matrices, each a checked rigid transform.
inline std::vector<Eigen::Isometry3d> poses_from_array(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& a, const char* what) {
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4) throw shape_error(a, what, "(N, 4, 4)", 3);
  std::vector<Eigen::Isometry3d> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.unchecked<3>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    Eigen::Matrix4d m;
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) m(j, k) = r(i, j, k);
    const std::string name = std::string(what) + "[" + std::to_string(i) + "]";
    out[static_cast<std::size_t>(i)] = checked_pose(m, name.c_str());
  }
  return out;
}

}  // namespace kin_core::bindings
