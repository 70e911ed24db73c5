#include "kin_core/workspace_model_builder.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <thread>

#include "kin_core/collision_scene.hpp"
#include "kin_core/errors.hpp"
#include "kin_core/parallel.hpp"

namespace kin_core {
namespace {

using Clock = std::chrono::steady_clock;

// One (class, d, face) entry of the 32 computed classes and the canonical problem it maps to.
struct Entry {
  int cls;
  Eigen::Vector3i d;
  int face;
  long problem;
  double yaw;  // the turn about base z from the canonical frame back to the real one
};

int class_kind(int cls) { return (cls / 4) * kOrientations + cls % 4; }

ServicerPose kind_pose(int kind) { return ServicerPose{Eigen::Vector3i::Zero(), kind / kOrientations, kind % kOrientations}; }

// Runs body over [0, n) on worker threads while the calling thread reports progress.
void run_with_progress(long n, int threads, const std::function<void(long, long)>& body,
                       const std::function<void(long, long)>& progress, std::atomic<long>& done,
                       long total) {
  std::exception_ptr error;
  std::atomic<bool> finished{false};
  std::thread runner([&] {
    try {
      parallel_chunks(n, worker_count(n, threads), [&](int, long b, long e) { body(b, e); });
    } catch (...) {
      error = std::current_exception();
    }
    finished = true;
  });
  while (!finished) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (progress) progress(done.load(), total);
  }
  runner.join();
  if (error) std::rethrow_exception(error);
}

// Sign of the first joint about the base z axis (+1 / -1), or 0 when it turns about another
// axis (then no base-yaw symmetry is used).
double first_joint_yaw_sign(const ArmModel& arm) {
  const SegmentDescription& s = arm.description().segments.front();
  if (s.axis.head<2>().norm() > 0) return 0.0;
  return s.axis.z() > 0 ? 1.0 : -1.0;
}

bool wrap_joint(const ArmModel& arm, int i, double& v) {
  for (double c : {v, v - 2 * M_PI, v + 2 * M_PI}) {
    if (c >= arm.lower()(i) && c <= arm.upper()(i)) {
      v = c;
      return true;
    }
  }
  return false;
}

}  // namespace

float joint_limit_margin(const ArmModel& arm, const Eigen::VectorXd& q) {
  double m = 1.0;
  for (int i = 0; i < arm.dof(); ++i) {
    const double half = 0.5 * (arm.upper()(i) - arm.lower()(i));
    m = std::min(m, std::min(q(i) - arm.lower()(i), arm.upper()(i) - q(i)) / half);
  }
  return static_cast<float>(std::max(0.0, m));
}

WorkspaceModelBuilder::WorkspaceModelBuilder(std::shared_ptr<const ArmModel> arm,
                                             WorkspaceBuildParameters parameters)
    : arm_(std::move(arm)), parameters_(parameters) {
  if (!(parameters_.edge > 0)) throw InputError("edge: must be > 0");
  if (parameters_.max_restarts < 0) throw InputError("max_restarts: must be >= 0");
}

int WorkspaceModelBuilder::radius() const {
  return static_cast<int>(std::ceil(arm_->reach() / parameters_.edge + 1.5));
}

float WorkspaceModelBuilder::check_directly(IkSolverPosLmaJl& solver, const std::shared_ptr<const ArmModel>& arm,
                                            double edge, int kind, const Eigen::Vector3i& d, int face, int rolls,
                                            Eigen::VectorXd* joints) {
  CollisionScene scene(arm);
  scene.add_box(edge * d.cast<double>(), Eigen::Vector3d::Constant(edge), 0);
  const Eigen::Isometry3d base = base_transform(kind_pose(kind), edge);
  const Eigen::Isometry3d target = base.inverse() * face_target(d, face, edge);
  if (target.translation().norm() > arm->reach() || scene.body_collides(base)) return -1.0f;
  const Eigen::VectorXd seed = 0.5 * (arm->lower() + arm->upper());
  auto free = [&](const Eigen::VectorXd& q) { return scene.is_collision_free(base, q, 0); };
  for (int r = 0; r < std::max(rolls, 1); ++r) {
    const Eigen::Isometry3d rolled = target * Eigen::AngleAxisd(2 * M_PI * r / std::max(rolls, 1), Eigen::Vector3d::UnitZ());
    const IkResult result = solver.solve(rolled, seed, free);
    if (result.success) {
      if (joints) *joints = result.q;
      return joint_limit_margin(*arm, result.q);
    }
  }
  return -1.0f;
}

WorkspaceModel WorkspaceModelBuilder::build(const std::function<void(long, long)>& progress) {
  const auto start = Clock::now();
  const double edge = parameters_.edge;
  const int r = radius();
  const int side = 2 * r + 1;
  const long per_class = static_cast<long>(side) * side * side * kFaces;
  const double yaw_sign = first_joint_yaw_sign(*arm_);
  stats_ = WorkspaceBuildStats{};

  // 1. Every target within reach, and the canonical IK problems they share.
  std::vector<Entry> entries;
  std::vector<Eigen::Isometry3d> problems;
  std::map<std::array<long long, 6>, long> problem_index;
  for (int cls = 0; cls < kComputedClasses; ++cls) {
    const Eigen::Isometry3d base_inv = base_transform(kind_pose(class_kind(cls)), edge).inverse();
    for (int dz = -r; dz <= r; ++dz)
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
          for (int f = 0; f < kFaces; ++f) {
            const Eigen::Vector3i d(dx, dy, dz);
            const Eigen::Isometry3d t = base_inv * face_target(d, f, edge);
            if (t.translation().norm() > arm_->reach()) continue;
            double yaw = 0.0;
            if (yaw_sign != 0.0) {
              const Eigen::Vector3d p = t.translation();
              const Eigen::Vector3d a = t.linear().col(2);
              yaw = p.head<2>().norm() > 1e-9 ? std::atan2(p.y(), p.x())
                                              : (a.head<2>().norm() > 1e-9 ? std::atan2(a.y(), a.x()) : 0.0);
            }
            const Eigen::Isometry3d canonical = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * t;
            std::array<long long, 6> key;
            for (int i = 0; i < 3; ++i) {
              key[i] = std::llround(canonical.translation()(i) * 1e7);
              key[3 + i] = std::llround(canonical.linear()(i, 2) * 1e7);
            }
            auto [it, inserted] = problem_index.emplace(key, static_cast<long>(problems.size()));
            if (inserted) problems.push_back(canonical);
            entries.push_back({cls, d, f, it->second, yaw_sign * yaw});
          }
  }
  stats_.targets = static_cast<long>(entries.size());
  stats_.ik_problems = static_cast<long>(problems.size());
  const long total = stats_.ik_problems + stats_.targets;
  std::atomic<long> done{0};
  std::atomic<long> ik_calls{0};

  IkOptions options;
  options.max_restarts = parameters_.max_restarts;
  options.random_seed = parameters_.random_seed;
  const Eigen::VectorXd seed = 0.5 * (arm_->lower() + arm_->upper());

  // 2. Solve each canonical problem once (pure IK; collisions depend on the real frame).
  std::vector<Eigen::VectorXd> solution(problems.size());
  std::vector<char> solved(problems.size(), 0);
  run_with_progress(static_cast<long>(problems.size()), parameters_.threads, [&](long b, long e) {
    IkSolverPosLmaJl solver(arm_, options);
    for (long i = b; i < e; ++i) {
      // Roll is free, but the last joint's limits leave a gap: a second roll half a turn
      // away covers the targets whose first roll falls into it.
      for (const double roll : {0.0, M_PI}) {
        const Eigen::Isometry3d t = problems[static_cast<std::size_t>(i)] * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
        const IkResult res = solver.solve(t, seed);
        ik_calls++;
        if (!res.success) continue;
        solved[static_cast<std::size_t>(i)] = 1;
        solution[static_cast<std::size_t>(i)] = res.q;
        break;
      }
      done++;
    }
  }, progress, done, total);

  // 3. Turn each solution back to its real frame and check collisions there; when that
  //    fails, solve the real target directly with the collision check inside IK.
  std::vector<float> classes(static_cast<std::size_t>(kComputedClasses * per_class), -1.0f);
  const int dof = arm_->dof();
  std::vector<float> dense_joints(classes.size() * static_cast<std::size_t>(dof), 0.0f);
  run_with_progress(static_cast<long>(entries.size()), parameters_.threads, [&](long b, long e) {
    IkSolverPosLmaJl solver(arm_, options);
    CollisionScene scene(arm_);
    const int box = scene.add_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(edge), 0);
    for (long i = b; i < e; ++i) {
      const Entry& en = entries[static_cast<std::size_t>(i)];
      const long s = cell_face_index(en.d, en.face, r);
      float q_out = -1.0f;
      if (solved[static_cast<std::size_t>(en.problem)]) {
        Eigen::VectorXd q = solution[static_cast<std::size_t>(en.problem)];
        q(0) += en.yaw;
        const Eigen::Isometry3d base = base_transform(kind_pose(class_kind(en.cls)), edge);
        scene.move_box(box, edge * en.d.cast<double>());
        if (scene.body_collides(base)) {
          q_out = -1.0f;  // the module would sit inside the servicer body
        } else if (wrap_joint(*arm_, 0, q(0)) && scene.is_collision_free(base, q, 0)) {
          q_out = joint_limit_margin(*arm_, q);
        } else {
          q_out = check_directly(solver, arm_, edge, class_kind(en.cls), en.d, en.face, 2, &q);
          ik_calls++;
        }
        if (q_out >= 0) {
          const std::size_t at = static_cast<std::size_t>(en.cls * per_class + s) * static_cast<std::size_t>(dof);
          for (int j = 0; j < dof; ++j) dense_joints[at + static_cast<std::size_t>(j)] = static_cast<float>(q(j));
        }
      }
      classes[static_cast<std::size_t>(en.cls * per_class + s)] = q_out;
      done++;
    }
  }, progress, done, total);
  if (progress) progress(total, total);

  stats_.ik_calls = ik_calls.load();
  stats_.reachable = static_cast<long>(std::count_if(classes.begin(), classes.end(), [](float q) { return q >= 0; }));
  std::vector<float> joints;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    if (classes[i] < 0) continue;
    joints.insert(joints.end(), dense_joints.begin() + static_cast<long>(i * dof),
                  dense_joints.begin() + static_cast<long>((i + 1) * dof));
  }
  stats_.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return WorkspaceModel(edge, r, std::move(classes), std::move(joints), dof);
}

std::vector<float> check_reach_batch(const std::shared_ptr<const ArmModel>& arm, double edge,
                                     const std::vector<ReachQuery>& queries, int rolls, const IkOptions& options,
                                     int threads, const std::function<void(long, long)>& progress) {
  std::vector<float> out(queries.size(), -1.0f);
  std::atomic<long> done{0};
  const long n = static_cast<long>(queries.size());
  run_with_progress(n, threads, [&](long b, long e) {
    IkSolverPosLmaJl solver(arm, options);
    for (long i = b; i < e; ++i) {
      const ReachQuery& q = queries[static_cast<std::size_t>(i)];
      if (q.kind < 0 || q.kind >= kPoseKinds) throw InputError("kind: expected 0..63");
      out[static_cast<std::size_t>(i)] = WorkspaceModelBuilder::check_directly(solver, arm, edge, q.kind, q.d, q.face, rolls);
      done++;
    }
  }, progress, done, n);
  return out;
}

}  // namespace kin_core
