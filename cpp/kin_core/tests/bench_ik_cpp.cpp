// Quick C++ timing of IkSolverPosLmaJl (the Python bench/ik.py is the reference figure).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "check.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/split_mix64.hpp"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 2000;
  auto arm = std::make_shared<const kin_core::ArmModel>(check::lwr4());
  kin_core::IkSolverPosLmaJl solver(arm);
  kin_core::SplitMix64 rng(42);
  std::vector<Eigen::Isometry3d> targets;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q(7);
    for (int j = 0; j < 7; ++j) q(j) = rng.uniform(arm->lower()(j), arm->upper()(j));
    targets.push_back(arm->forward(q));
  }
  const Eigen::VectorXd seed = Eigen::VectorXd::Zero(7);
  int ok = 0;
  long attempts = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (const auto& t : targets) {
    auto r = solver.solve(t, seed);
    ok += r.success;
    attempts += r.attempts;
  }
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("success %.3f%%  mean %.4f ms  attempts/solve %.2f\n", 100.0 * ok / n, ms / n,
              double(attempts) / n);
}
