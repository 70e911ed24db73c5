#include <array>
#include <climits>
#include <mutex>
#include <string>

#include "bindings.hpp"
#include "kin_core/grasp_confirmer.hpp"

namespace kin_core::bindings {
namespace {

// The confirmer plus a lock: its IK solver is not thread-safe, and confirm() releases the GIL.
struct LockedGraspConfirmer {
  LockedGraspConfirmer(std::shared_ptr<const ArmModel> arm, std::shared_ptr<const WorkspaceModel> model,
                       IkOptions options)
      : confirmer(std::move(arm), std::move(model), options) {}
  GraspConfirmer confirmer;
  std::mutex mutex;
};

std::vector<SceneCell> cells_from_rows(const std::vector<std::array<int, 4>>& rows) {
  std::vector<SceneCell> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back({{r[0], r[1], r[2]}, r[3]});
  return out;
}

py::object joints_or_none(const std::optional<Eigen::VectorXd>& q) { return q ? py::cast(*q) : py::none(); }

// GraspConfirmer::body_fits_rows for the (N, 5) integer array `rows_in`, as a bool array
// (N,): an int32 array in C order (the workspace model's answers) is read where it lies;
// another integer type is copied, its values checked against the int range.
py::array_t<bool> body_fits_rows(const GraspConfirmer& confirmer, const CellOccupancy& occupancy,
                                 const py::object& rows_in, const Eigen::Vector3i& origin) {
  using Rows = GraspConfirmer::PoseRows;
  const std::string what = "body_fits_rows: rows";
  const py::array rows = py::array::ensure(rows_in);
  if (!rows || (rows.dtype().kind() != 'i' && rows.dtype().kind() != 'u')) {
    throw InputError(what + ": expected an integer array (N, 5), got " +
                     (rows ? std::string(py::str(rows.dtype())) : std::string("no array")));
  }
  if (rows.ndim() != 2 || rows.shape(1) != 5) throw shape_error(rows, what, "(N, 5)", 2);
  const auto n = static_cast<Eigen::Index>(rows.shape(0));
  Eigen::Array<bool, Eigen::Dynamic, 1> fits;
  if (rows.dtype().is(py::dtype::of<int>())) {
    using Ints = py::array_t<int, py::array::c_style | py::array::forcecast>;
    const Ints ints = Ints::ensure(rows);  // no copy when already in C order
    fits = confirmer.body_fits_rows(occupancy, Eigen::Map<const Rows>(ints.data(), n, 5), origin);
  } else {
    using Longs = py::array_t<long long, py::array::c_style | py::array::forcecast>;
    const Longs longs = Longs::ensure(rows);
    const auto r = longs.unchecked<2>();
    Rows copy(n, 5);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < 5; ++k) {
        const long long v = r(i, k);
        if (v < INT_MIN || v > INT_MAX) throw InputError(what + "[" + std::to_string(i) + "]: values beyond the int range");
        copy(i, k) = static_cast<int>(v);
      }
    }
    fits = confirmer.body_fits_rows(occupancy, copy, origin);
  }
  return py::array_t<bool>(static_cast<py::ssize_t>(fits.size()), fits.data());
}

}  // namespace

void init_grasp_confirmer(py::module_& m) {
  py::class_<CellOccupancy>(m, "CellOccupancy",
                            "Which cells hold a module (its number) and which world directions its "
                            "payloads face (bits, +x -x +y -y +z -z): the scene source of confirm_near.")
      .def(py::init<>())
      .def(
          "occupy",
          [](CellOccupancy& o, const CellArg& cell, int id, int payloads) { o.occupy(cell_of(cell), id, payloads); },
          py::arg("cell"), py::arg("id"), py::arg("payloads") = 0,
           "Puts module id (0 or more) in cell (3,), payload direction bits 0..63.")
      .def(
          "occupy_all",
          [](CellOccupancy& o, const py::object& cells_in, const py::object& ids_in, const py::object& payloads_in) {
            const py::array cells = py::array::ensure(cells_in);
            const py::array ids = py::array::ensure(ids_in);
            const py::array payloads = py::array::ensure(payloads_in);
            const auto integer = [](const py::array& a) {
              return a && (a.dtype().kind() == 'i' || a.dtype().kind() == 'u');
            };
            const std::string expected = "occupy_all: expected integer arrays cells (N, 3), ids (N,) and payloads (N,)";
            if (!integer(cells) || !integer(ids) || !integer(payloads)) {
              const auto dtype = [](const py::array& a) {
                return a ? std::string(py::str(a.dtype())) : std::string("no array");
              };
              throw InputError(expected + ", got " + dtype(cells) + ", " + dtype(ids) + " and " + dtype(payloads));
            }
            const auto n = static_cast<py::ssize_t>(ids.size());
            if (cells.ndim() != 2 || cells.shape(0) != n || cells.shape(1) != 3 || ids.ndim() != 1 ||
                payloads.ndim() != 1 || payloads.size() != n) {
              throw InputError(expected + ", got shapes " + shape_text(cells) + ", " + shape_text(ids) + " and " +
                               shape_text(payloads));
            }
            using Ints = py::array_t<long long, py::array::c_style | py::array::forcecast>;
            const Ints cells64 = Ints::ensure(cells), ids64 = Ints::ensure(ids), payloads64 = Ints::ensure(payloads);
            const auto c = cells64.unchecked<2>();
            const auto id = ids64.unchecked<1>();
            const auto bits = payloads64.unchecked<1>();
            std::vector<CellOccupancy::Placement> placements(static_cast<std::size_t>(n));
            for (py::ssize_t i = 0; i < n; ++i) {
              // What CellOccupancy checks comes as int: a value beyond that is named here.
              const std::array<long long, 5> row{c(i, 0), c(i, 1), c(i, 2), id(i), bits(i)};
              for (std::size_t k = 0; k < row.size(); ++k) {
                if (row[k] < INT_MIN || row[k] > INT_MAX) {
                  const char* field = k < 3 ? "cells" : k == 3 ? "ids" : "payloads";
                  throw InputError("occupy_all: " + std::string(field) + "[" + std::to_string(i) +
                                   "]: coordinates or values beyond the int range");
                }
              }
              placements[static_cast<std::size_t>(i)] = {
                  {static_cast<int>(row[0]), static_cast<int>(row[1]), static_cast<int>(row[2])},
                  static_cast<int>(row[3]),
                  static_cast<int>(row[4])};
            }
            o.occupy_all(placements);
          },
          py::arg("cells"), py::arg("ids"), py::arg("payloads"),
          "occupy for each row: integer arrays cells (N, 3), ids (N,), payload bits (N,); all or, on bad "
          "input, none.")
      .def(
          "vacate", [](CellOccupancy& o, const CellArg& cell) { o.vacate(cell_of(cell)); }, py::arg("cell"),
          "Empties cell (3,).")
      .def(
          "at",
          [](const CellOccupancy& o, const CellArg& cell) -> py::object {
            const CellOccupancy::Module* m = o.at(cell_of(cell));
            if (m == nullptr) return py::none();
            return py::make_tuple(m->id, static_cast<unsigned>(m->payloads));
          },
          py::arg("cell"), "(id, payload bits) of the module in cell (3,), or None.")
      .def(
          "box_signature",
          [](const CellOccupancy& o, const CellArg& lo, const CellArg& hi, const CellArg& origin, int marked) {
            return py::bytes(o.box_signature(cell_of(lo), cell_of(hi), cell_of(origin), marked));
          },
          py::arg("lo"), py::arg("hi"), py::arg("origin"), py::arg("marked") = -1,
          "The box lo..hi as bytes, relative to origin: equal exactly when the same offsets hold "
          "modules with the same payloads and the same one (id marked) marked.")
      .def("__len__", &CellOccupancy::size);
  py::class_<LockedGraspConfirmer>(m, "GraspConfirmer",
                                   "Confirms a workspace-model answer in a scene: IK from the model's own "
                                   "configuration, collision-checked (GraspConfirmer).")
      .def(py::init<std::shared_ptr<const ArmModel>, std::shared_ptr<const WorkspaceModel>, IkOptions>(),
           py::arg("arm"), py::arg("model"), py::arg("options") = IkOptions{})
      .def(
          "confirm",
          [](LockedGraspConfirmer& s, int kind, const Eigen::Vector3i& d, int face,
             const std::vector<std::array<int, 4>>& cells, int grasped_tag) -> py::object {
            const std::vector<SceneCell> scene = cells_from_rows(cells);
            std::optional<Eigen::VectorXd> q;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(s.mutex);
              q = s.confirmer.confirm(kind, d, face, scene, grasped_tag);
            }
            return joints_or_none(q);
          },
          py::arg("kind"), py::arg("d"), py::arg("face"), py::arg("cells"), py::arg("grasped_tag") = kNoTag,
          "Joints (dof,) grasping face 0..5 of the module at cell offset d (3,) from pose kind 0..63 "
          "(base cell at the origin), clear of the module-sized boxes cells: rows (x, y, z, tag) "
          "(relative to the base cell; the tool may touch those tagged grasped_tag); None if none.")
      .def(
          "confirm_near",
          [](LockedGraspConfirmer& s, const CellOccupancy& occupancy, int kind, const CellArg& base_arg,
             const CellArg& target_arg, int face, int exclude) -> py::object {
            const Eigen::Vector3i base_cell = cell_of(base_arg);
            const Eigen::Vector3i target_cell = cell_of(target_arg);
            // The occupancy is read with the GIL held (Python code may change it); IK runs without.
            const std::vector<SceneCell> cells = s.confirmer.scene_near(occupancy, base_cell, target_cell, exclude);
            std::optional<Eigen::VectorXd> q;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(s.mutex);
              q = s.confirmer.confirm_memoised(kind, target_cell - base_cell, face, cells);
            }
            return joints_or_none(q);
          },
          py::arg("occupancy"), py::arg("kind"), py::arg("base_cell"), py::arg("target_cell"), py::arg("face"),
          py::arg("exclude") = -1,
          "confirm for face 0..5 of the module at target_cell (3,) from pose kind 0..63 at base_cell (3,), "
          "in the scene of occupancy near the base (module exclude left out); kept per problem.")
      .def(
          "tool_blocked",
          [](const LockedGraspConfirmer& s, const CellOccupancy& occupancy, const CellArg& target_cell, int face,
             int exclude) { return s.confirmer.tool_blocked(occupancy, cell_of(target_cell), face, exclude); },
          py::arg("occupancy"), py::arg("target_cell"), py::arg("face"), py::arg("exclude") = -1,
          "True when the tool grasping face 0..5 of the module at target_cell (3,) lies deep in a module other "
          "than that one (module exclude left out) or in front of a payload: then confirm_near says no from "
          "every pose.")
      .def_property_readonly(
          "near_cells", [](const LockedGraspConfirmer& s) { return s.confirmer.near_cells(); },
          "Radius (cells, from the base cell's centre) within which scene_near takes modules.")
      .def_property_readonly(
          "reach_cells", [](const LockedGraspConfirmer& s) { return s.confirmer.reach_cells(); },
          "How far (cells, on each axis) from a base cell scene_near and body_fits look.")
      .def(
          "body_fits",
          [](const LockedGraspConfirmer& s, const CellOccupancy& occupancy, int kind, const CellArg& base_cell) {
            // A few lookups in tables fixed at construction: no lock, and the GIL stays held.
            return s.confirmer.body_fits(occupancy, kind, cell_of(base_cell));
          },
          py::arg("occupancy"), py::arg("kind"), py::arg("base_cell"),
          "True when no module of occupancy stands in a cell (body_cells) that the servicer body of pose kind "
          "0..63 at base_cell (3,) occupies.")
      .def(
          "body_fits_rows",
          [](const LockedGraspConfirmer& s, const CellOccupancy& occupancy, const py::object& rows,
             const Eigen::Vector3i& origin) { return body_fits_rows(s.confirmer, occupancy, rows, origin); },
          py::arg("occupancy"), py::arg("rows"), py::arg("origin"),
          "body_fits for each row of rows (N, 5) int: (x, y, z, offset, orientation), the pose of kind "
          "8 * offset + orientation at base cell origin (3,) + (x, y, z); bool (N,). The occupancy must hold "
          "every cell within reach_cells of those base cells.")
      .def(
          "body_cells",
          [](const LockedGraspConfirmer& s, int kind) {
            std::vector<std::array<int, 3>> rows;
            for (const Eigen::Vector3i& c : s.confirmer.body_cells(kind)) rows.push_back({c.x(), c.y(), c.z()});
            return rows;
          },
          py::arg("kind"),
          "Cells (relative to the base cell) that the servicer body of pose kind 0..63 occupies (its bounding box "
          "reaches into them by more than the contact tolerance), in cell order.")
      .def(
          "scene_near",
          [](const LockedGraspConfirmer& s, const CellOccupancy& occupancy, const Eigen::Vector3i& base_cell,
             const Eigen::Vector3i& target_cell, int exclude) {
            std::vector<std::array<int, 4>> rows;
            for (const SceneCell& c : s.confirmer.scene_near(occupancy, base_cell, target_cell, exclude)) {
              rows.push_back({c.cell.x(), c.cell.y(), c.cell.z(), c.tag});
            }
            return rows;
          },
          py::arg("occupancy"), py::arg("base_cell"), py::arg("target_cell"), py::arg("exclude") = -1,
          "The boxes confirm_near checks: rows (x, y, z, tag) relative to base_cell, in cell order.");
}

}  // namespace kin_core::bindings
