#include "kin_core/cell_occupancy.hpp"

#include <cstring>
#include <string>

#include "kin_core/errors.hpp"

namespace kin_core {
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
  for_each_in_box(lo, hi, [&out](const Cell& cell, const Module& m) { out.emplace_back(cell, m); });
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
