#include "kin_core/joint_path_planner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include "kin_core/errors.hpp"
#include "kin_core/split_mix64.hpp"

namespace kin_core {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// OMPL's seeds are 32-bit and must not be 0: the k-th seed of a plan, drawn from its seed.
std::uint32_t local_seed(std::uint32_t seed, std::uint64_t k) {
  SplitMix64 rng(static_cast<std::uint64_t>(seed) * 0x100000001ULL + k);
  const auto s = static_cast<std::uint32_t>(rng.next() >> 32);
  return s == 0 ? 1 : s;
}

Eigen::VectorXd joints_of(const ob::State* s, int dof) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return Eigen::Map<const Eigen::VectorXd>(v->values, dof);
}

void set_joints(ob::State* s, const Eigen::VectorXd& q) {
  auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  for (Eigen::Index i = 0; i < q.size(); ++i) v->values[i] = q(i);
}

// RealVectorStateSampler with its own seed.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// RRTConnect with its own seed and exact linear nearest neighbours.
class SeededRRTConnect : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
    tStart_ = std::make_shared<ompl::NearestNeighborsLinear<Motion*>>();
    tGoal_ = std::make_shared<ompl::NearestNeighborsLinear<Motion*>>();
  }
};

class SeededPathSimplifier : public og::PathSimplifier {
 public:
  SeededPathSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

// What the OMPL callbacks share: the scene, the base, a probe (one thread: the planner's).
struct MotionCheck {
  const JointPathChecker& checker;
  const CollisionScene& scene;
  const Eigen::Isometry3d& base;
  ArmCollisionProbe probe;
  Eigen::VectorXd reach;
  int dof;
};

// The checker as OMPL's motion validator: the same samples as JointPathChecker::check.
class CheckerMotionValidator : public ob::MotionValidator {
 public:
  CheckerMotionValidator(ob::SpaceInformation* si, MotionCheck& check) : ob::MotionValidator(si), check_(check) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool free = check_.checker.segment_is_free(check_.scene, check_.base, check_.probe, check_.reach,
                                                     joints_of(s1, check_.dof), joints_of(s2, check_.dof));
    free ? ++valid_ : ++invalid_;
    return free;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    const Eigen::VectorXd q1 = joints_of(s1, check_.dof);
    const Eigen::VectorXd q2 = joints_of(s2, check_.dof);
    const double t = check_.checker.free_fraction(check_.scene, check_.base, check_.probe, check_.reach, q1, q2);
    if (t >= 1.0) {
      ++valid_;
      return true;
    }
    if (last_valid.first != nullptr) set_joints(last_valid.first, q1 + t * (q2 - q1));
    last_valid.second = t;
    ++invalid_;
    return false;
  }

 private:
  MotionCheck& check_;
};

RowMatrixXd rows_of(const std::vector<Eigen::VectorXd>& waypoints) {
  RowMatrixXd out(static_cast<Eigen::Index>(waypoints.size()), waypoints.front().size());
  for (std::size_t i = 0; i < waypoints.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = waypoints[i].transpose();
  return out;
}

RowMatrixXd rows_of(const og::PathGeometric& path, int dof) {
  RowMatrixXd out(static_cast<Eigen::Index>(path.getStateCount()), dof);
  for (std::size_t i = 0; i < path.getStateCount(); ++i) {
    out.row(static_cast<Eigen::Index>(i)) = joints_of(path.getState(i), dof).transpose();
  }
  return out;
}

void check_joints_named(const ArmModel& arm, const Eigen::VectorXd& q, const std::string& what) {
  try {
    arm.check_joints(q);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

// Drops consecutive duplicate waypoints (a retreat of zero length, a stow equal to an end).
RowMatrixXd without_repeats(const std::vector<Eigen::VectorXd>& waypoints) {
  std::vector<Eigen::VectorXd> kept;
  for (const Eigen::VectorXd& q : waypoints) {
    if (kept.empty() || (kept.back() - q).cwiseAbs().maxCoeff() > 1e-12) kept.push_back(q);
  }
  if (kept.size() == 1) kept.push_back(kept.front());  // start == goal: a path of one segment
  return rows_of(kept);
}

}  // namespace

const char* strategy_name(PathStrategy s) {
  switch (s) {
    case PathStrategy::kStraight:
      return "straight";
    case PathStrategy::kRetreatApproach:
      return "retreat_approach";
    case PathStrategy::kSampled:
      return "sampled";
    case PathStrategy::kNone:
      break;
  }
  return "none";
}

JointPathPlanner::JointPathPlanner(std::shared_ptr<const ArmModel> arm, JointPathPlannerOptions options)
    : arm_(std::move(arm)),
      options_(options),
      checker_(arm_, options.max_step),
      ik_(arm_, [] {
        IkOptions o;
        o.max_restarts = 0;  // a retreat stays near the joints it starts from, or is not made
        return o;
      }()) {
  if (!std::isfinite(options_.retreat) || options_.retreat < 0) throw InputError("retreat: expected a length >= 0");
  if (!std::isfinite(options_.line_step) || options_.line_step <= 0) {
    throw InputError("line_step: expected a positive length");
  }
  if (options_.max_iterations < 1) throw InputError("max_iterations: expected 1 or more");
  if (!std::isfinite(options_.max_seconds) || options_.max_seconds <= 0) {
    throw InputError("max_seconds: expected a positive time");
  }
  if (!std::isfinite(options_.range) || options_.range < 0) throw InputError("range: expected radians >= 0");
  if (options_.simplify_rounds < 0) throw InputError("simplify_rounds: expected 0 or more");
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);  // not a line per plan on the console
}

std::optional<std::vector<Eigen::VectorXd>> JointPathPlanner::retreat_from(const Eigen::Isometry3d& base,
                                                                           const Eigen::VectorXd& q,
                                                                           const Eigen::Vector3d& normal,
                                                                           double distance) {
  const Eigen::Vector3d n_base = base.linear().transpose() * normal.normalized();
  const Eigen::Isometry3d from = arm_->forward(q);
  const long steps = std::max(1L, static_cast<long>(std::ceil(distance / options_.line_step - 1e-9)));
  std::vector<Eigen::VectorXd> out;
  Eigen::VectorXd seed = q;
  for (long k = 1; k <= steps; ++k) {
    Eigen::Isometry3d target = from;
    target.translation() += distance * static_cast<double>(k) / static_cast<double>(steps) * n_base;
    if (!arm_->may_reach(target)) return std::nullopt;
    const IkResult r = ik_.solve(target, seed);
    if (!r.success) return std::nullopt;
    out.push_back(r.q);
    seed = r.q;
  }
  return out;
}

std::optional<RowMatrixXd> JointPathPlanner::sampled(const CollisionScene& scene, const JointPathRequest& request,
                                                     const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                                                     JointPathPlan& plan, std::vector<std::string>& reasons) {
  const int dof = arm_->dof();
  auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned int>(dof));
  ob::RealVectorBounds bounds(static_cast<unsigned int>(dof));
  for (int i = 0; i < dof; ++i) {
    bounds.setLow(static_cast<unsigned int>(i), arm_->lower()(i));
    bounds.setHigh(static_cast<unsigned int>(i), arm_->upper()(i));
  }
  space->setBounds(bounds);
  std::uint64_t samplers = 0;
  const std::uint32_t seed = options_.random_seed;
  space->setStateSamplerAllocator([seed, &samplers](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, local_seed(seed, 16 + samplers++));
  });

  MotionCheck check{checker_, scene, request.base, ArmCollisionProbe(*arm_, request.contacts),
                    checker_.joint_reach(request.contacts.grasped), dof};
  og::SimpleSetup setup(space);
  const ob::SpaceInformationPtr si = setup.getSpaceInformation();
  setup.setStateValidityChecker([this, &check, dof](const ob::State* s) {
    const Eigen::VectorXd q = joints_of(s, dof);
    return arm_->within_limits(q) && !check.scene.first_collision(check.base, q, check.probe);
  });
  si->setMotionValidator(std::make_shared<CheckerMotionValidator>(si.get(), check));
  // OMPL's own resolution (a fraction of the space's extent) is used by none of the parts
  // here, which all check motions with the checker; set it to a joint step that moves no point
  // more than max_step (|dp| <= |R| |dq| by Cauchy-Schwarz), for anything that would.
  si->setStateValidityCheckingResolution(
      std::min(1.0, options_.max_step / check.reach.norm() / space->getMaximumExtent()));
  auto planner = std::make_shared<SeededRRTConnect>(si, local_seed(seed, 1));
  if (options_.range > 0) planner->setRange(options_.range);
  setup.setPlanner(planner);
  ob::ScopedState<> start(space), goal(space);
  set_joints(start.get(), from);
  set_joints(goal.get(), to);
  setup.setStartAndGoalStates(start, goal);
  setup.setup();

  long iterations = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.max_seconds);
  bool out_of_time = false;
  const ob::PlannerTerminationCondition ptc([&] {
    if (++iterations > options_.max_iterations) return true;
    out_of_time = std::chrono::steady_clock::now() > deadline;
    return out_of_time;
  });
  const ob::PlannerStatus status = setup.solve(ptc);
  plan.iterations = std::min(iterations, options_.max_iterations);
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !setup.haveExactSolutionPath()) {
    char why[96];
    if (out_of_time) {
      std::snprintf(why, sizeof why, "sampled: no path within the time limit (%g s)", options_.max_seconds);
    } else {
      std::snprintf(why, sizeof why, "sampled: no path within %ld RRTConnect iterations", options_.max_iterations);
    }
    reasons.push_back(why);
    return std::nullopt;
  }
  og::PathGeometric path = setup.getSolutionPath();
  const RowMatrixXd raw = rows_of(path, dof);
  if (options_.simplify_rounds > 0) {
    SeededPathSimplifier simplifier(si, local_seed(seed, 2));
    for (int round = 0; round < options_.simplify_rounds; ++round) {
      const bool reduced = simplifier.reduceVertices(path);
      const bool shortened = simplifier.shortcutPath(path);
      if (!reduced && !shortened) break;
    }
    simplifier.reduceVertices(path);
  }
  const RowMatrixXd simplified = rows_of(path, dof);
  plan.check = checker_.check(scene, request.base, simplified, request.contacts);
  if (plan.check.ok()) return simplified;
  // A shortcut may start from a point between two samples of a segment, which no check saw.
  plan.check = checker_.check(scene, request.base, raw, request.contacts);
  if (plan.check.ok()) return raw;
  reasons.push_back("sampled: the path fails its check: " + checker_.describe(plan.check));
  return std::nullopt;
}

JointPathPlan JointPathPlanner::plan(const CollisionScene& scene, const JointPathRequest& request) {
  check_joints_named(*arm_, request.start, "start");
  check_joints_named(*arm_, request.goal, "goal");
  if (request.stow) check_joints_named(*arm_, *request.stow, "stow");
  for (const auto* n : {&request.start_normal, &request.goal_normal}) {
    if (*n && (!(*n)->allFinite() || (*n)->norm() < 1e-9)) throw InputError("face normal: expected a finite non-zero vector");
  }
  if (!request.base.matrix().allFinite()) throw InputError("base: every entry must be finite");
  if (request.contacts.grasped) request.contacts.grasped->check();

  JointPathPlan plan;
  std::vector<std::string> reasons;  // why each strategy failed
  const auto failed = [&] {
    for (std::size_t i = 0; i < reasons.size(); ++i) plan.failure += (i ? "; " : "") + reasons[i];
    return plan;
  };
  const auto attempt = [&](const RowMatrixXd& path, PathStrategy strategy, const char* name) {
    plan.check = checker_.check(scene, request.base, path, request.contacts);
    if (plan.check.ok()) {
      plan.success = true;
      plan.strategy = strategy;
      plan.path = path;
      return true;
    }
    reasons.push_back(std::string(name) + ": " + checker_.describe(plan.check));
    return false;
  };
  // The ends themselves: if one collides, no strategy can help.
  for (const auto& [q, what] : {std::pair{&request.start, "start"}, std::pair{&request.goal, "goal"}}) {
    const RowMatrixXd one = q->transpose();
    plan.check = checker_.check(scene, request.base, one, request.contacts);
    if (!plan.check.ok()) {
      reasons.push_back(std::string(what) + ": " + checker_.describe(plan.check));
      return failed();
    }
  }
  if (attempt(without_repeats({request.start, request.goal}), PathStrategy::kStraight, "straight")) return plan;

  // The retreat and approach lines (kept only when they are free): waypoints along the face
  // normals, from the start and to the goal.
  // A held module goes its own thickness along the normal further: out of its slot.
  const auto line = [&](const Eigen::VectorXd& q, const std::optional<Eigen::Vector3d>& normal, const char* why) {
    std::optional<std::vector<Eigen::VectorXd>> out;
    if (!normal || options_.retreat <= 0) return out;
    double distance = options_.retreat;
    if (request.contacts.grasped) {
      const GraspedModule& g = *request.contacts.grasped;
      const Eigen::Matrix3d box = (request.base * arm_->forward(q) * g.pose_in_tool).linear();
      distance += (box.transpose() * normal->normalized()).cwiseAbs().dot(g.size);
    }
    out = retreat_from(request.base, q, *normal, distance);
    if (out) {
      std::vector<Eigen::VectorXd> whole{q};
      whole.insert(whole.end(), out->begin(), out->end());
      if (!checker_.check(scene, request.base, rows_of(whole), request.contacts).ok()) out.reset();
    }
    if (!out) reasons.push_back(std::string("retreat_approach: ") + why);
    return out;
  };
  const auto out_of_start = line(request.start, request.start_normal, "no free retreat from the start's face");
  const auto out_of_goal = line(request.goal, request.goal_normal, "no free approach to the goal's face");
  std::vector<Eigen::VectorXd> via{request.start};
  if (out_of_start) via.insert(via.end(), out_of_start->begin(), out_of_start->end());
  if (request.stow) via.push_back(*request.stow);
  if (out_of_goal) via.insert(via.end(), out_of_goal->rbegin(), out_of_goal->rend());
  via.push_back(request.goal);
  if (via.size() > 2 && attempt(without_repeats(via), PathStrategy::kRetreatApproach, "retreat_approach")) {
    return plan;
  }

  const Eigen::VectorXd from = out_of_start ? out_of_start->back() : request.start;
  const Eigen::VectorXd to = out_of_goal ? out_of_goal->back() : request.goal;
  const std::optional<RowMatrixXd> middle = sampled(scene, request, from, to, plan, reasons);
  if (!middle) return failed();
  std::vector<Eigen::VectorXd> waypoints{request.start};
  if (out_of_start) waypoints.insert(waypoints.end(), out_of_start->begin(), out_of_start->end());
  for (Eigen::Index i = 0; i < middle->rows(); ++i) waypoints.push_back(middle->row(i).transpose());
  if (out_of_goal) waypoints.insert(waypoints.end(), out_of_goal->rbegin(), out_of_goal->rend());
  waypoints.push_back(request.goal);
  const RowMatrixXd path = without_repeats(waypoints);
  if (attempt(path, PathStrategy::kSampled, "sampled")) return plan;
  return failed();
}

}  // namespace kin_core
