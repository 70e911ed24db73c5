#include "kin_core/batch_ik.hpp"

#include "kin_core/errors.hpp"
#include "kin_core/parallel.hpp"

namespace kin_core {

BatchIkResult solve_ik_batch(const std::shared_ptr<const ArmModel>& arm, const IkOptions& options,
                             const std::vector<Eigen::Isometry3d>& targets, const RowMatrixXd& seeds,
                             int threads) {
  const long n = static_cast<long>(targets.size());
  require_size("seeds columns (joints)", arm->dof(), seeds.cols());
  if (seeds.rows() != 1 && seeds.rows() != n) {
    throw InputError("seeds rows: expected 1 or " + std::to_string(n) + ", got " +
                     std::to_string(seeds.rows()));
  }
  if (!seeds.allFinite()) throw InputError("seeds: every entry must be finite (got NaN or inf)");
  BatchIkResult out;
  out.q.resize(n, arm->dof());
  std::vector<char> ok(static_cast<std::size_t>(n), 0);
  const int workers = worker_count(n / 16 + 1, threads);
  parallel_chunks(n, workers, [&](int, long begin, long end) {
    IkSolverPosLmaJl solver(arm, options);
    for (long i = begin; i < end; ++i) {
      const Eigen::VectorXd seed = seeds.row(seeds.rows() == 1 ? 0 : i).transpose();
      const IkResult r = solver.solve(targets[static_cast<std::size_t>(i)], seed);
      out.q.row(i) = r.success ? r.q.transpose() : seed.transpose();
      ok[static_cast<std::size_t>(i)] = r.success ? 1 : 0;
    }
  });
  out.success.assign(ok.begin(), ok.end());
  return out;
}

}  // namespace kin_core
