// CellOccupancy: in_box against a brute-force scan of random clients, through occupy and
// vacate; box signatures of shifted copies; bad input.
#include <limits>
#include <map>
#include <string>

#include "check.hpp"
#include "kin_core/cell_occupancy.hpp"

using namespace kin_core;
using Cell = CellOccupancy::Cell;

static int pick(SplitMix64& rng, int lo, int hi) { return lo + static_cast<int>(rng.next() % (hi - lo + 1)); }

static Eigen::Vector3i random_cell(SplitMix64& rng, int r) {
  return {pick(rng, -r, r), pick(rng, -r, r), pick(rng, -r, r)};
}

TEST(in_box_is_every_occupied_cell_in_the_box_in_cell_order) {
  SplitMix64 rng(7);
  for (int round = 0; round < 200; ++round) {
    CellOccupancy occ;
    std::map<Cell, int> truth;
    const int spread = pick(rng, 1, 12);
    for (int i = 0; i < 80; ++i) {
      const Eigen::Vector3i c = random_cell(rng, spread);
      if (rng.next() % 4 == 0) {
        occ.vacate(c);
        truth.erase({c.x(), c.y(), c.z()});
      } else {
        occ.occupy(c, i, i % 64);
        truth[{c.x(), c.y(), c.z()}] = i;
      }
    }
    CHECK(occ.size() == truth.size());
    for (const auto& [c, id] : truth) {
      const CellOccupancy::Module* m = occ.at({c[0], c[1], c[2]});
      CHECK(m != nullptr && m->id == id);
    }
    Eigen::Vector3i lo = random_cell(rng, spread + 2);
    Eigen::Vector3i hi = lo + Eigen::Vector3i(pick(rng, 0, 9), pick(rng, 0, 9), pick(rng, 0, 9));
    std::vector<std::pair<Cell, int>> want;
    for (const auto& [c, id] : truth) {
      if (c[0] >= lo.x() && c[0] <= hi.x() && c[1] >= lo.y() && c[1] <= hi.y() && c[2] >= lo.z() && c[2] <= hi.z()) {
        want.emplace_back(c, id);
      }
    }
    const auto got = occ.in_box(lo, hi);
    CHECK(got.size() == want.size());
    for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) {
      CHECK(got[i].first == want[i].first);
      CHECK(got[i].second.id == want[i].second);
      CHECK(got[i].second.payloads == want[i].second % 64);
    }
  }
}

TEST(box_signatures_are_equal_exactly_for_equal_boxes_relative_to_their_origins) {
  SplitMix64 rng(11);
  for (int round = 0; round < 200; ++round) {
    CellOccupancy a, b;
    const Eigen::Vector3i shift = random_cell(rng, 50);
    const Eigen::Vector3i lo(-3, -3, -3), hi(3, 3, 3);
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector3i c = random_cell(rng, 5);  // some fall outside the box
      const int payloads = pick(rng, 0, 63);
      a.occupy(c, i, payloads);
      b.occupy(c + shift, 100 + i, payloads);  // other ids: only the marked one counts
    }
    const int marked = pick(rng, 0, 29);
    const std::string sa = a.box_signature(lo, hi, Eigen::Vector3i::Zero(), marked);
    CHECK(sa == b.box_signature(lo + shift, hi + shift, shift, 100 + marked));
    CHECK(sa.size() == a.in_box(lo, hi).size() * 14);
    // One change inside the box changes the signature: a payload, the mark, a module more.
    const auto inside = a.in_box(lo, hi);
    if (inside.empty()) continue;
    const auto& [cell, module] = inside[static_cast<std::size_t>(pick(rng, 0, static_cast<int>(inside.size()) - 1))];
    const Eigen::Vector3i c(cell[0], cell[1], cell[2]);
    CHECK(sa != a.box_signature(lo, hi, Eigen::Vector3i::Zero(), module.id == marked ? -1 : module.id));
    b.occupy(c + shift, 999, module.payloads ^ 1);
    CHECK(sa != b.box_signature(lo + shift, hi + shift, shift, 100 + marked));
    b.vacate(c + shift);
    CHECK(sa != b.box_signature(lo + shift, hi + shift, shift, 100 + marked));
  }
}

TEST(at_and_replace) {
  CellOccupancy occ;
  occ.occupy({1, 2, 3}, 4, 0b100001);
  CHECK(occ.at({1, 2, 3}) != nullptr && occ.at({1, 2, 3})->id == 4 && occ.at({1, 2, 3})->payloads == 0b100001);
  occ.occupy({1, 2, 3}, 5, 0);
  CHECK(occ.at({1, 2, 3})->id == 5 && occ.size() == 1);
  occ.vacate({1, 2, 3});
  occ.vacate({1, 2, 3});  // already empty: nothing happens
  CHECK(occ.at({1, 2, 3}) == nullptr && occ.size() == 0);
}

TEST(inverted_and_far_boxes_are_empty_and_safe) {
  CellOccupancy occ;
  occ.occupy({0, 0, 0}, 1, 0);
  occ.occupy({CellOccupancy::kMaxCoordinate, 0, 0}, 2, 0);
  CHECK(occ.in_box({1, 0, 0}, {0, 0, 0}).empty());
  CHECK(occ.in_box({0, 1, 0}, {0, 0, 0}).empty());
  const int big = std::numeric_limits<int>::max();
  const auto all = occ.in_box({-big, -big, -big}, {big, big, big});  // no overflow: clamped
  CHECK(all.size() == 2 && all[1].second.id == 2);
}

TEST(bad_input_throws_and_changes_nothing) {
  CellOccupancy occ;
  CHECK_THROWS(occ.occupy({0, 0, 0}, -1, 0));
  CHECK_THROWS(occ.occupy({0, 0, 0}, 1, 64));
  CHECK_THROWS(occ.occupy({CellOccupancy::kMaxCoordinate + 1, 0, 0}, 1, 0));
  CHECK_THROWS(occ.occupy_all({{{0, 0, 0}, 1, 0}, {{1, 0, 0}, 2, -1}}));  // the second is bad: none
  CHECK(occ.size() == 0);
  occ.occupy_all({{{0, 0, 0}, 1, 0}, {{1, 0, 0}, 2, 0b10}});
  CHECK(occ.size() == 2 && occ.at({1, 0, 0})->payloads == 0b10);
}

TEST_MAIN()
