#include <mutex>

#include "bindings.hpp"
#include "kin_core/batch_ik.hpp"
#include "kin_core/collision_scene.hpp"
#include "kin_core/grasp_confirmer.hpp"

namespace kin_core::bindings {
namespace {

// The solver plus a lock: KDL solvers are not thread-safe, and solve() releases the GIL.
struct LockedIkSolver {
  LockedIkSolver(std::shared_ptr<const ArmModel> arm, IkOptions options)
      : arm(arm), options(options), solver(arm, options), swivel(std::move(arm)) {}
  std::shared_ptr<const ArmModel> arm;
  IkOptions options;
  IkSolverPosLmaJl solver;
  ElbowSwivelCheck swivel;
  std::mutex mutex;
};

}  // namespace

void init_ik(py::module_& m) {
  py::class_<IkOptions>(m, "IkOptions", "Tunables of the IK solver.")
      .def(py::init<>())
      .def_readwrite("max_restarts", &IkOptions::max_restarts)
      .def_readwrite("max_iterations", &IkOptions::max_iterations)
      .def_readwrite("eps_position", &IkOptions::eps_position)
      .def_readwrite("eps_rotation", &IkOptions::eps_rotation)
      .def_readwrite("candidates", &IkOptions::candidates)
      .def_readwrite("random_seed", &IkOptions::random_seed);

  py::class_<IkResult>(m, "IkResult", "Outcome of one IK solve; q is valid only if success.")
      .def_readonly("success", &IkResult::success)
      .def_readonly("q", &IkResult::q)
      .def_readonly("attempts", &IkResult::attempts)
      .def_readonly("position_error", &IkResult::position_error)
      .def_readonly("rotation_error", &IkResult::rotation_error)
      .def("__bool__", [](const IkResult& r) { return r.success; })
      .def("__repr__", [](const IkResult& r) {
        return std::string("IkResult(success=") + (r.success ? "True" : "False") +
               ", attempts=" + std::to_string(r.attempts) + ")";
      });

  py::class_<LockedIkSolver>(m, "IkSolver",
                             "Joint-limited IK: KDL LMA with seeded restarts (IkSolverPosLmaJl).")
      .def(py::init<std::shared_ptr<const ArmModel>, IkOptions>(), py::arg("arm"),
           py::arg("options") = IkOptions{})
      .def_property_readonly("options", [](const LockedIkSolver& s) { return s.options; })
      .def(
          "solve",
          [](LockedIkSolver& s, const Eigen::Matrix4d& target, const Eigen::VectorXd& seed) {
            const Eigen::Isometry3d t = checked_pose(target, "target");
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(s.mutex);
            return s.solver.solve(t, seed);
          },
          py::arg("target"), py::arg("seed"),
          "Solves for the gripper frame target (4, 4) from seed (dof,), radians; returns the "
          "in-limit solution nearest the seed, or success=False when unreachable.")
      .def(
          "solve_in_scene",
          [](LockedIkSolver& s, const Eigen::Matrix4d& target, const Eigen::VectorXd& seed,
             const CollisionScene& scene, const Eigen::Matrix4d& base, int grasped_tag) {
            const Eigen::Isometry3d t = checked_pose(target, "target");
            const Eigen::Isometry3d b = checked_pose(base, "base");
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(s.mutex);
            return solve_in_scene(s.solver, s.swivel, scene, b, t, seed, grasped_tag);
          },
          py::arg("target"), py::arg("seed"), py::arg("scene"), py::arg("base"), py::arg("grasped_tag") = kNoTag,
          "As solve(target (4, 4) in the base frame, seed), but a solution counts only when the arm "
          "mounted at base (4, 4, client frame) is collision-free in scene (the tool may touch "
          "boxes tagged grasped_tag); restarts go on past colliding solutions, unless the elbow "
          "swivel check proves that every configuration collides (then attempts == 1).")
      .def(
          "solve_batch",
          [](LockedIkSolver& s, const py::array_t<double, py::array::c_style | py::array::forcecast>& targets,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& seeds, int threads) {
            const std::vector<Eigen::Isometry3d> poses = poses_from_array(targets, "targets");
            if (seeds.ndim() != 1 && seeds.ndim() != 2) throw shape_error(seeds, "seeds", "(dof,) or (N, dof)", 2);
            const long rows = seeds.ndim() == 1 ? 1 : static_cast<long>(seeds.shape(0));
            const long cols = static_cast<long>(seeds.ndim() == 1 ? seeds.shape(0) : seeds.shape(1));
            RowMatrixXd seed_matrix = Eigen::Map<const RowMatrixXd>(seeds.data(), rows, cols);
            BatchIkResult result;
            {
              py::gil_scoped_release release;
              result = solve_ik_batch(s.arm, s.options, poses, seed_matrix, threads);
            }
            py::array_t<bool> ok(static_cast<py::ssize_t>(result.success.size()));
            auto w = ok.mutable_unchecked<1>();
            for (std::size_t i = 0; i < result.success.size(); ++i) w(static_cast<py::ssize_t>(i)) = result.success[i];
            return py::make_tuple(result.q, ok);
          },
          py::arg("targets"), py::arg("seeds"), py::arg("threads") = 0,
          "Solves targets (N, 4, 4) from seeds (dof,) or (N, dof) on all cores (threads=0); "
          "returns (q (N, dof), success (N,) bool), equal to N single solve() calls.");
}

}  // namespace kin_core::bindings
