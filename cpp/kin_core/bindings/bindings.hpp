// Shared declarations of the binding files: one init_X per header of kin_core.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <vector>

#include "kin_core/errors.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"

namespace kin_core::bindings {

namespace py = pybind11;

void init_arm_model(py::module_& m);
void init_ik(py::module_& m);
void init_collision_scene(py::module_& m);
void init_workspace(py::module_& m);
void init_grasp_confirmer(py::module_& m);

/// Checks an (N, rows, cols) float array and returns its N matrices.
inline std::vector<Eigen::Isometry3d> poses_from_array(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& a, const char* what) {
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4) {
    throw InputError(std::string(what) + ": expected an array of shape (N, 4, 4), got ndim " +
                     std::to_string(a.ndim()));
  }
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
