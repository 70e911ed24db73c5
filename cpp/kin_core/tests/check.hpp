// A minimal test harness: CHECK records failures, main() returns their count. Each test file
// is one ctest executable.
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/split_mix64.hpp"

namespace check {

inline int& failures() {
  static int n = 0;
  return n;
}

inline std::vector<std::pair<std::string, std::function<void()>>>& registry() {
  static std::vector<std::pair<std::string, std::function<void()>>> r;
  return r;
}

struct Register {
  Register(const char* name, std::function<void()> f) { registry().emplace_back(name, std::move(f)); }
};

inline int run_all() {
  for (auto& [name, f] : registry()) {
    const int before = failures();
    try {
      f();
    } catch (const std::exception& e) {
      std::printf("  exception: %s\n", e.what());
      ++failures();
    }
    std::printf("%s %s\n", failures() == before ? "PASS" : "FAIL", name.c_str());
  }
  return failures();
}

/// The KUKA LWR 4+ of python/oos/data/arms/lwr4.yaml, in SI units.
inline kin_core::ArmDescription lwr4() {
  const double d = M_PI / 180.0;
  kin_core::ArmDescription a;
  a.name = "kuka-lwr4plus";
  const double len[7] = {0.3105, 0, 0.40, 0, 0.39, 0, 0.078};
  const double rad[7] = {0.07, 0, 0.065, 0, 0.06, 0, 0.05};
  const Eigen::Vector3d axes[7] = {{0, 0, 1}, {0, -1, 0}, {0, 0, 1}, {0, 1, 0},
                                   {0, 0, 1}, {0, -1, 0}, {0, 0, 1}};
  for (int i = 0; i < 7; ++i) {
    const double lim = (i % 2 == 0 ? 170 : 120) * d;
    a.segments.push_back({"j" + std::to_string(i + 1), axes[i], -lim, lim, {0, 0, len[i]}, rad[i]});
  }
  a.tool = {"interface-adapter", {0, 0, 0.12}, 0.05};
  a.servicer_body = {{0.5, 0.5, 0.4}, {0, 0, -0.2}};
  return a;
}

/// A uniform joint configuration within the arm's limits.
inline Eigen::VectorXd random_q(const kin_core::ArmModel& a, kin_core::SplitMix64& rng) {
  Eigen::VectorXd q(a.dof());
  for (int i = 0; i < a.dof(); ++i) q(i) = rng.uniform(a.lower()(i), a.upper()(i));
  return q;
}

}  // namespace check

#define TEST(name)                                              \
  static void name();                                           \
  static const check::Register register_##name(#name, name);    \
  static void name()

#define CHECK(cond)                                                          \
  do {                                                                       \
    if (!(cond)) {                                                           \
      std::printf("  %s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++check::failures();                                                   \
    }                                                                        \
  } while (0)

#define CHECK_NEAR(a, b, tol) CHECK(std::abs((a) - (b)) <= (tol))

#define CHECK_THROWS(expr)        \
  do {                            \
    bool thrown = false;          \
    try {                         \
      (void)(expr);               \
    } catch (const std::exception&) { \
      thrown = true;              \
    }                             \
    CHECK(thrown);                \
  } while (0)

#define TEST_MAIN() \
  int main() { return check::run_all() == 0 ? 0 : 1; }
