#include "kin_core/cell_occupancy.hpp"

#include <cstring>
#include <string>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

CellOccupancy::Cell key(const Eigen::Vector3i& c) { return {c.x(), c.y(), c.z()}; }

}  // namespace

void CellOccupancy::check_cell(const Eigen::Vector3i& cell, const char* what) {
  if ((cell.array().abs() > kMaxCoordinate).any()) {
    throw InputError(std::string(what) + ": coordinates beyond +-" + std::to_string(kMaxCoordinate));
  }
}

void CellOccupancy::check(const Eigen::Vector3i& cell, int id, int payloads) {
  check_cell(cell, "cell");
  if (id < 0) throw InputError("module id: expected 0 or more, got " + std::to_string(id));
  if (payloads < 0 || payloads >= (1 << kFaces)) {
    throw InputError("payloads: expected direction bits 0..63, got " + std::to_string(payloads));
  }
}

void CellOccupancy::occupy(const Eigen::Vector3i& cell, int id, int payloads) {
  check(cell, id, payloads);
  cells_[key(cell)] = Module{id, static_cast<std::uint8_t>(payloads)};
}

void CellOccupancy::occupy_all(const std::vector<Placement>& placements) {
  for (std::size_t i = 0; i < placements.size(); ++i) {
    try {
      check(placements[i].cell, placements[i].id, placements[i].payloads);
    } catch (const InputError& e) {
      throw InputError("placements[" + std::to_string(i) + "]: " + e.what());
    }
  }
  for (const Placement& p : placements) cells_[key(p.cell)] = Module{p.id, static_cast<std::uint8_t>(p.payloads)};
}

void CellOccupancy::vacate(const Eigen::Vector3i& cell) { cells_.erase(key(cell)); }

const CellOccupancy::Module* CellOccupancy::at(const Eigen::Vector3i& cell) const {
  const auto it = cells_.find(key(cell));
  return it == cells_.end() ? nullptr : &it->second;
}

std::vector<std::pair<CellOccupancy::Cell, CellOccupancy::Module>> CellOccupancy::in_box(
    const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  std::vector<std::pair<Cell, Module>> out;
  // Only occupied cells can be found: clamp the box to where they may be (no overflow below).
  const Eigen::Vector3i a = lo.cwiseMax(-kMaxCoordinate);
  const Eigen::Vector3i b = hi.cwiseMin(kMaxCoordinate);
  // One ordered range per (x, y) row of the box; the search jumps over empty rows.
  for (int x = a.x(); x <= b.x(); ++x) {
    for (int y = a.y(); y <= b.y();) {
      auto it = cells_.lower_bound({x, y, a.z()});
      if (it == cells_.end() || it->first[0] != x) break;
      if (it->first[1] != y) {  // rows y .. it's row - 1 are empty: search that row from a.z
        y = it->first[1];
        continue;
      }
      for (; it != cells_.end() && it->first[0] == x && it->first[1] == y && it->first[2] <= b.z(); ++it) {
        out.emplace_back(it->first, it->second);
      }
      ++y;
    }
  }
  return out;
}

std::string CellOccupancy::box_signature(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                                         const Eigen::Vector3i& origin, int marked) const {
  const auto entries = in_box(lo, hi);
  constexpr std::size_t kEntry = 3 * sizeof(std::int32_t) + 2;
  std::string out(entries.size() * kEntry, '\0');
  char* p = out.data();
  for (const auto& [cell, module] : entries) {
    for (int axis = 0; axis < 3; ++axis) {
      // Cells and origin lie within kMaxCoordinate, so the offset fits an int32.
      const std::int32_t d = cell[static_cast<std::size_t>(axis)] - origin[axis];
      std::memcpy(p, &d, sizeof d);
      p += sizeof d;
    }
    *p++ = static_cast<char>(module.payloads);
    *p++ = static_cast<char>(module.id == marked ? 1 : 0);
  }
  return out;
}

}  // namespace kin_core
