// GraspConfirmer's servicer-body checks: body_fits_rows against body_fits row by row on a
// random scene; bad rows.
#include <memory>
#include <vector>

#include "check.hpp"
#include "kin_core/grasp_confirmer.hpp"

using namespace kin_core;

// The body checks read only the arm's servicer body and the model's cell edge: a model that
// reaches nothing (built in no time) serves.
static GraspConfirmer confirmer() {
  auto arm = std::make_shared<const ArmModel>(check::lwr4());
  const int radius = 4;
  const long side = 2 * radius + 1;
  auto model = std::make_shared<const WorkspaceModel>(
      0.40, radius, std::vector<float>(static_cast<std::size_t>(kComputedClasses * side * side * side * kFaces), -1.0f));
  return GraspConfirmer(arm, model);
}

static int pick(SplitMix64& rng, int lo, int hi) { return lo + static_cast<int>(rng.next() % (hi - lo + 1)); }

TEST(body_fits_rows_is_body_fits_row_by_row) {
  const GraspConfirmer g = confirmer();
  SplitMix64 rng(11);
  CellOccupancy occ;
  for (int i = 0; i < 300; ++i) occ.occupy({pick(rng, -5, 5), pick(rng, -5, 5), pick(rng, -5, 5)}, i, 0);
  const Eigen::Vector3i origin(2, -1, 3);
  GraspConfirmer::PoseRows rows(2000, 5);
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    rows.row(i) << pick(rng, -9, 5), pick(rng, -4, 9), pick(rng, -10, 4), pick(rng, 0, 7), pick(rng, 0, 7);
  }
  const Eigen::Array<bool, Eigen::Dynamic, 1> fits = g.body_fits_rows(occ, rows, origin);
  CHECK(fits.size() == rows.rows());
  int yes = 0;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    const Eigen::Vector3i base = origin + rows.row(i).head<3>().transpose();
    CHECK(fits(i) == g.body_fits(occ, 8 * rows(i, 3) + rows(i, 4), base));
    yes += fits(i);
  }
  CHECK(yes > 100 && yes < 1900);  // the scene decides both ways
  CHECK(g.body_fits_rows(occ, GraspConfirmer::PoseRows(0, 5), origin).size() == 0);
}

TEST(bad_rows_throw) {
  const GraspConfirmer g = confirmer();
  const CellOccupancy occ;
  GraspConfirmer::PoseRows rows(2, 5);
  rows << 0, 0, 0, 0, 0, 0, 0, 0, 8, 0;  // the second: offset 8
  CHECK_THROWS(g.body_fits_rows(occ, rows, {0, 0, 0}));
  rows.row(1) << 0, 0, 0, 0, -1;
  CHECK_THROWS(g.body_fits_rows(occ, rows, {0, 0, 0}));
  rows.row(1) << CellOccupancy::kMaxCoordinate + 1, 0, 0, 0, 0;
  CHECK_THROWS(g.body_fits_rows(occ, rows, {0, 0, 0}));
  rows.row(1) << CellOccupancy::kMaxCoordinate, 0, 0, 0, 0;  // the base cell beyond it
  CHECK_THROWS(g.body_fits_rows(occ, rows, {1, 0, 0}));
  rows.row(1) << 0, 0, 0, 7, 7;
  CHECK_THROWS(g.body_fits_rows(occ, rows, {0, CellOccupancy::kMaxCoordinate + 1, 0}));
  CHECK(g.body_fits_rows(occ, rows, {0, 0, 0}).all());  // an empty scene
}

TEST_MAIN()
