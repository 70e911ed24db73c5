#include "bindings.hpp"
#include "kin_core/pose_grid.hpp"
#include "kin_core/workspace_model_builder.hpp"

namespace kin_core::bindings {
namespace {

py::tuple pose_tuple(const ServicerPose& p) {
  return py::make_tuple(py::make_tuple(p.cell.x(), p.cell.y(), p.cell.z()), p.offset, p.orientation);
}

ServicerPose pose_from(const Eigen::Vector3i& cell, int offset, int orientation) {
  ServicerPose p{cell, offset, orientation};
  check_pose(p);
  return p;
}

FaceTarget target_from(const Eigen::Vector3i& cell, int face) {
  face_direction(face);  // validates
  return FaceTarget{cell, face};
}

py::list candidates(const std::vector<PoseCandidate>& list) {
  py::list out;
  for (const PoseCandidate& c : list) out.append(py::make_tuple(pose_tuple(c.pose), c.quality));
  return out;
}

}  // namespace

void init_workspace(py::module_& m) {
  m.attr("POSE_KINDS") = kPoseKinds;
  m.def("base_transform",
        [](const Eigen::Vector3i& cell, int offset, int orientation, double edge) {
          return base_transform(pose_from(cell, offset, orientation), edge).matrix();
        },
        py::arg("cell"), py::arg("offset"), py::arg("orientation"), py::arg("edge"),
        "Arm base frame (4, 4) of the servicer pose (cell (3,), offset 0..7, orientation 0..7).");
  m.def("face_target",
        [](const Eigen::Vector3i& cell, int face, double edge) { return face_target(cell, face, edge).matrix(); },
        py::arg("cell"), py::arg("face"), py::arg("edge"),
        "Gripper frame (4, 4) grasping face 0..5 (+x,-x,+y,-y,+z,-z) of the module in cell.");

  py::class_<WorkspaceBuildParameters>(m, "WorkspaceBuildParameters", "Parameters of a workspace build.")
      .def(py::init<>())
      .def_readwrite("edge", &WorkspaceBuildParameters::edge)
      .def_readwrite("max_restarts", &WorkspaceBuildParameters::max_restarts)
      .def_readwrite("threads", &WorkspaceBuildParameters::threads)
      .def_readwrite("random_seed", &WorkspaceBuildParameters::random_seed);

  py::class_<WorkspaceBuildStats>(m, "WorkspaceBuildStats", "Counts of the work a build did.")
      .def_readonly("targets", &WorkspaceBuildStats::targets)
      .def_readonly("ik_problems", &WorkspaceBuildStats::ik_problems)
      .def_readonly("ik_calls", &WorkspaceBuildStats::ik_calls)
      .def_readonly("reachable", &WorkspaceBuildStats::reachable)
      .def_readonly("seconds", &WorkspaceBuildStats::seconds);

  py::class_<WorkspaceModel, std::shared_ptr<WorkspaceModel>>(m, "WorkspaceModel",
                                                              "Forward and inverse reachability model.")
      .def(py::init([](double edge, int radius, const py::array_t<float, py::array::c_style | py::array::forcecast>& classes,
                       const py::array_t<float, py::array::c_style | py::array::forcecast>& joints, int dof) {
             std::vector<float> c(classes.data(), classes.data() + classes.size());
             std::vector<float> j(joints.data(), joints.data() + joints.size());
             return std::make_shared<WorkspaceModel>(edge, radius, std::move(c), std::move(j), dof);
           }),
           py::arg("edge"), py::arg("radius"), py::arg("classes"), py::arg("joints"), py::arg("dof"),
           "Rebuilds a model from its stored tables (see classes and joints).")
      .def_property_readonly("edge", &WorkspaceModel::edge)
      .def_property_readonly("radius", &WorkspaceModel::radius)
      .def_property_readonly("classes",
                             [](const WorkspaceModel& w) {
                               return py::array_t<float>(static_cast<py::ssize_t>(w.classes().size()), w.classes().data());
                             },
                             "The 32 computed classes as a flat float32 array (for storage).")
      .def_property_readonly("joints",
                             [](const WorkspaceModel& w) {
                               return py::array_t<float>(static_cast<py::ssize_t>(w.joints().size()), w.joints().data());
                             },
                             "Joints of the reachable computed entries, flat float32 (for storage).")
      .def_property_readonly("dof", &WorkspaceModel::dof)
      .def(
          "seed_joints",
          [](const WorkspaceModel& w, int kind, const Eigen::Vector3i& d, int face) -> py::object {
            const Eigen::VectorXd q = w.seed_joints(kind, d, face);
            if (q.size() == 0) return py::none();
            return py::cast(q);
          },
          py::arg("kind"), py::arg("d"), py::arg("face"),
          "Joints (dof,) the build found for (kind, d, face), or None: a good IK seed.")
      .def("quality", &WorkspaceModel::quality, py::arg("kind"), py::arg("d"), py::arg("face"),
           "Quality (>= 0) of face 0..5 at cell offset d (3,) from pose kind 0..63; -1 if unreachable.")
      .def("reaches",
           [](const WorkspaceModel& w, const Eigen::Vector3i& pose_cell, int offset, int orientation,
              const Eigen::Vector3i& cell, int face) {
             return w.reaches(pose_from(pose_cell, offset, orientation), target_from(cell, face));
           },
           py::arg("pose_cell"), py::arg("offset"), py::arg("orientation"), py::arg("cell"), py::arg("face"),
           "Forward lookup: does the pose reach face 0..5 of the module in cell?")
      .def("reaches_batch",
           [](const WorkspaceModel& w, const Eigen::Matrix<int, Eigen::Dynamic, 9, Eigen::RowMajor>& rows) {
             py::array_t<bool> out(rows.rows());
             auto o = out.mutable_unchecked<1>();
             {
               py::gil_scoped_release release;
               for (Eigen::Index i = 0; i < rows.rows(); ++i) {  // reaches() checks each pose
                 const ServicerPose pose{{rows(i, 0), rows(i, 1), rows(i, 2)}, rows(i, 3), rows(i, 4)};
                 o(i) = w.reaches(pose, FaceTarget{{rows(i, 6), rows(i, 7), rows(i, 8)}, rows(i, 5)});
               }
             }
             return out;
           },
           py::arg("rows"),
           "Vectorised lookup over rows (N, 9) int: pose cell (3), offset, orientation, face, module cell (3).")
      .def("poses_reaching",
           [](const WorkspaceModel& w, const Eigen::Vector3i& cell, int face) {
             return candidates(w.poses_reaching(target_from(cell, face)));
           },
           py::arg("cell"), py::arg("face"),
           "Inverse model: [((cell, offset, orientation), quality)] reaching the face, best first.")
      .def("poses_reaching_all",
           [](const WorkspaceModel& w, const std::vector<std::pair<Eigen::Vector3i, int>>& targets) {
             std::vector<FaceTarget> t;
             for (const auto& [c, f] : targets) t.push_back(target_from(c, f));
             std::vector<PoseCandidate> found;
             {
               py::gil_scoped_release release;
               found = w.poses_reaching_all(t);
             }
             const auto n = static_cast<py::ssize_t>(found.size());
             py::array_t<int> poses({n, py::ssize_t{5}});
             py::array_t<float> quality(n);
             auto p = poses.mutable_unchecked<2>();
             auto q = quality.mutable_unchecked<1>();
             for (py::ssize_t i = 0; i < n; ++i) {
               const PoseCandidate& c = found[static_cast<std::size_t>(i)];
               p(i, 0) = c.pose.cell.x();
               p(i, 1) = c.pose.cell.y();
               p(i, 2) = c.pose.cell.z();
               p(i, 3) = c.pose.offset;
               p(i, 4) = c.pose.orientation;
               q(i) = c.quality;
             }
             return py::make_tuple(poses, quality);
           },
           py::arg("targets"),
           "Poses that reach every (cell, face) target (pose grid AND), ranked by worst quality: "
           "(poses (N, 5) int32 rows cell x, y, z, offset, orientation; quality (N,) float32).")
      .def("any_pose_reaches_all",
           [](const WorkspaceModel& w, const std::vector<std::pair<Eigen::Vector3i, int>>& targets) {
             std::vector<FaceTarget> t;
             for (const auto& [c, f] : targets) t.push_back(target_from(c, f));
             return w.any_pose_reaches_all(t);
           },
           py::arg("targets"), "Whether some pose reaches every (cell, face) target (poses_reaching_all is not empty).")
      .def("faces_reachable",
           [](const WorkspaceModel& w, const Eigen::Vector3i& pose_cell, int offset, int orientation) {
             py::list out;
             for (const ReachableFace& r : w.faces_reachable(pose_from(pose_cell, offset, orientation))) {
               out.append(py::make_tuple(py::make_tuple(r.target.cell.x(), r.target.cell.y(), r.target.cell.z()),
                                         r.target.face, r.quality));
             }
             return out;
           },
           py::arg("pose_cell"), py::arg("offset"), py::arg("orientation"),
           "Forward model: [(cell, face, quality)] reachable from the pose.")
      .def_property_readonly("reachable_entries", &WorkspaceModel::reachable_entries);

  py::class_<WorkspaceModelBuilder>(m, "WorkspaceModelBuilder", "Builds a WorkspaceModel by IK + collision.")
      .def(py::init<std::shared_ptr<const ArmModel>, WorkspaceBuildParameters>(), py::arg("arm"),
           py::arg("parameters") = WorkspaceBuildParameters{})
      .def_property_readonly("radius", &WorkspaceModelBuilder::radius)
      .def_property_readonly("stats", &WorkspaceModelBuilder::stats)
      .def(
          "build",
          [](WorkspaceModelBuilder& b, const py::object& progress) {
            std::function<void(long, long)> report;
            if (!progress.is_none()) {
              report = [progress](long done, long total) {
                py::gil_scoped_acquire acquire;
                progress(done, total);
              };
            }
            py::gil_scoped_release release;
            return std::make_shared<WorkspaceModel>(b.build(report));
          },
          py::arg("progress") = py::none(),
          "Builds the model on all cores; progress(done, total) is called now and then.");

  m.def(
      "check_reach_batch",
      [](const std::shared_ptr<const ArmModel>& arm, double edge,
         const Eigen::Matrix<int, Eigen::Dynamic, 5, Eigen::RowMajor>& rows, int rolls, const IkOptions& options,
         int threads, const py::object& progress) {
        std::vector<ReachQuery> queries;
        for (Eigen::Index i = 0; i < rows.rows(); ++i) {
          face_direction(rows(i, 4));  // validates
          queries.push_back({rows(i, 0), Eigen::Vector3i(rows(i, 1), rows(i, 2), rows(i, 3)), rows(i, 4)});
        }
        std::function<void(long, long)> report;
        if (!progress.is_none()) {
          report = [progress](long done, long total) {
            py::gil_scoped_acquire acquire;
            progress(done, total);
          };
        }
        std::vector<float> q;
        {
          py::gil_scoped_release release;
          q = check_reach_batch(arm, edge, queries, rolls, options, threads, report);
        }
        return py::array_t<float>(static_cast<py::ssize_t>(q.size()), q.data());
      },
      py::arg("arm"), py::arg("edge"), py::arg("rows"), py::arg("rolls"), py::arg("options"),
      py::arg("threads") = 0, py::arg("progress") = py::none(),
      "Direct IK + collision checks (empty scene) for rows (N, 5) int: kind, d (3), face. "
      "Tries `rolls` gripper rolls; returns quality (N,) float32, -1 where unreachable.");

  py::class_<PoseGrid>(m, "PoseGrid", "Per base cell, a 64-bit set of servicer pose kinds.")
      .def(py::init<const Eigen::Vector3i&, const Eigen::Vector3i&>(), py::arg("lo"), py::arg("hi"))
      .def_static(
          "reaching",
          [](const WorkspaceModel& w, const Eigen::Vector3i& cell, int face) {
            return PoseGrid::reaching(w, target_from(cell, face));
          },
          py::arg("model"), py::arg("cell"), py::arg("face"),
          "The grid just covering the poses that reach face 0..5 of the module in cell, filled.")
      .def_property_readonly("lo", &PoseGrid::lo, "Lowest base cell (3,), inclusive.")
      .def_property_readonly("hi", &PoseGrid::hi, "Highest base cell (3,), inclusive.")
      .def_property_readonly("cells", &PoseGrid::cells, "Number of cells in the grid.")
      .def("bits", &PoseGrid::bits, py::arg("cell"), "The 64-bit pose set of cell (3,) (0 outside).")
      .def("set", &PoseGrid::set, py::arg("cell"), py::arg("kind"), "Adds pose kind 0..63 at cell (3,).")
      .def(
          "add_reaching",
          [](PoseGrid& g, const WorkspaceModel& w, const Eigen::Vector3i& cell, int face) {
            g.add_reaching(w, target_from(cell, face));
          },
          py::arg("model"), py::arg("cell"), py::arg("face"),
          "Adds every pose inside the grid that reaches face 0..5 of the module in cell.")
      .def(
          "intersect",
          [](PoseGrid& g, const PoseGrid& other) {
            py::gil_scoped_release release;
            g.intersect(other);
          },
          py::arg("other"), "Keeps only the poses also in other (bitwise AND over the grid).")
      .def("count", &PoseGrid::count, "Number of poses in the grid.")
      .def("poses",
           [](const PoseGrid& g) {
             py::list out;
             for (const ServicerPose& p : g.poses()) out.append(pose_tuple(p));
             return out;
           },
           "Every pose [(cell, offset, orientation)] in cell order (x fastest), then kind.")
      .def(
          "words", [](PoseGrid& g) { return py::array_t<std::uint64_t>(g.cells(), g.words().data(), py::cast(&g)); },
          "The grid's words (cells,) uint64, x fastest, as a writable view.");
}

}  // namespace kin_core::bindings
