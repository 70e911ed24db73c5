// Quick C++ timing of the workspace build (bench/workspace.py is the reference figure).
#include <cstdio>

#include "check.hpp"
#include "kin_core/workspace_model_builder.hpp"

int main() {
  auto arm = std::make_shared<const kin_core::ArmModel>(check::lwr4());
  kin_core::WorkspaceModelBuilder builder(arm, {});
  const kin_core::WorkspaceModel m = builder.build();
  const auto& s = builder.stats();
  std::printf("targets %ld problems %ld ik calls %ld reachable %ld (%.1f%%) in %.2f s, radius %d\n", s.targets,
              s.ik_problems, s.ik_calls, s.reachable, 100.0 * s.reachable / s.targets, s.seconds, m.radius());
}
