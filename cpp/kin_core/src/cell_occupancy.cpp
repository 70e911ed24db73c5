#include "kin_core/cell_occupancy.hpp"

#include <algorithm>
#include <cstring>
#include <string>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

// The first entry of `column` at or above height z.
template <typename C>
auto first_at_or_above(C& column, int z) {
  return std::lower_bound(column.begin(), column.end(), z, [](const auto& e, int v) { return e.first < v; });
}

}  // namespace

void CellOccupancy::put(const Eigen::Vector3i& cell, const Module& module) {
  Column& c = columns_[{cell.x(), cell.y()}];
  const auto it = first_at_or_above(c, cell.z());
  if (it != c.end() && it->first == cell.z()) {
    it->second = module;
  } else {
    c.insert(it, {cell.z(), module});
    ++size_;
  }
}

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
  put(cell, Module{id, static_cast<std::uint8_t>(payloads)});
}

void CellOccupancy::occupy_all(const std::vector<Placement>& placements) {
  for (std::size_t i = 0; i < placements.size(); ++i) {
    try {
      check(placements[i].cell, placements[i].id, placements[i].payloads);
    } catch (const InputError& e) {
      throw InputError("placements[" + std::to_string(i) + "]: " + e.what());
    }
  }
  for (const Placement& p : placements) put(p.cell, Module{p.id, static_cast<std::uint8_t>(p.payloads)});
}

void CellOccupancy::vacate(const Eigen::Vector3i& cell) {
  const auto col = columns_.find({cell.x(), cell.y()});
  if (col == columns_.end()) return;
  Column& c = col->second;
  const auto it = first_at_or_above(c, cell.z());
  if (it == c.end() || it->first != cell.z()) return;
  c.erase(it);
  --size_;
  if (c.empty()) columns_.erase(col);
}

const CellOccupancy::Module* CellOccupancy::at(const Eigen::Vector3i& cell) const {
  const auto col = columns_.find({cell.x(), cell.y()});
  if (col == columns_.end()) return nullptr;
  const Column& c = col->second;
  const auto it = first_at_or_above(c, cell.z());
  return it == c.end() || it->first != cell.z() ? nullptr : &it->second;
}

std::vector<std::pair<CellOccupancy::Cell, CellOccupancy::Module>> CellOccupancy::in_box(
    const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  std::vector<std::pair<Cell, Module>> out;
  // Only occupied cells can be found: clamp the box to where they may be (no overflow below).
  const Eigen::Vector3i a = lo.cwiseMax(-kMaxCoordinate);
  const Eigen::Vector3i b = hi.cwiseMin(kMaxCoordinate);
  if ((a.array() > b.array()).any()) return out;
  // One search per x row of the box; rows without a column in the box are jumped over.
  for (int x = a.x(); x <= b.x();) {
    auto col = columns_.lower_bound({x, a.y()});
    if (col == columns_.end()) break;
    if (col->first[0] != x) {  // nothing at x from a.y on: go to the next column's row
      if (col->first[0] > b.x()) break;
      x = col->first[0];
      continue;
    }
    for (; col != columns_.end() && col->first[0] == x && col->first[1] <= b.y(); ++col) {
      const Column& c = col->second;
      for (auto it = first_at_or_above(c, a.z()); it != c.end() && it->first <= b.z(); ++it) {
        out.push_back({Cell{x, col->first[1], it->first}, it->second});
      }
    }
    ++x;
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
