#include "kin_core/collision_scene.hpp"

#include <limits>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

// Tag of a scene box, stored in FCL's user data (the address of the int in Box).
int tag_of(const fcl::CollisionObjectd* o) { return *static_cast<const int*>(o->getUserData()); }

struct CollideQuery {
  int ignore_tag;
  bool hit = false;
};

bool collide_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<CollideQuery*>(data);
  // One of the two is the probe (no user data); the other is a scene box.
  const fcl::CollisionObjectd* scene = a->getUserData() ? a : b;
  if (tag_of(scene) == q->ignore_tag && q->ignore_tag != kNoTag) return false;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  if (fcl::collide(a, b, request, result) > 0) q->hit = true;
  return q->hit;  // true stops the traversal
}

struct DistanceQuery {
  int ignore_tag;
  double best = std::numeric_limits<double>::infinity();
};

bool distance_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data, double& dist) {
  auto* q = static_cast<DistanceQuery*>(data);
  const fcl::CollisionObjectd* scene = a->getUserData() ? a : b;
  if (tag_of(scene) == q->ignore_tag && q->ignore_tag != kNoTag) {
    dist = q->best;
    return false;
  }
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(a, b, request, result);
  q->best = std::min(q->best, std::max(0.0, result.min_distance));
  dist = q->best;
  return q->best <= 0.0;
}

void check_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  if (!center.allFinite()) throw InputError("box center: every entry must be finite");
  if (!size.allFinite() || (size.array() <= 0).any()) {
    throw InputError("box size: expected three positive lengths");
  }
}

}  // namespace

CollisionScene::CollisionScene(std::shared_ptr<const ArmModel> arm)
    : arm_(std::move(arm)),
      body_geometry_(std::make_shared<fcl::Boxd>(arm_->description().servicer_body.size)),
      manager_(std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>()) {
  // A link's capsule has the same radius and length in every configuration: make it once.
  for (const LinkCapsule& c : arm_->capsules(Eigen::VectorXd::Zero(arm_->dof()))) {
    link_geometries_.push_back(std::make_shared<fcl::Capsuled>(c.radius, (c.b - c.a).norm()));
  }
}

int CollisionScene::add_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, int tag) {
  check_box(center, size);
  const int id = next_id_++;
  const Eigen::Vector3d shrunk = (size.array() - 2 * kContactTolerance).max(kContactTolerance).matrix();
  auto geometry = std::make_shared<fcl::Boxd>(shrunk);
  Box b{std::make_unique<fcl::CollisionObjectd>(geometry), tag, 0.5 * shrunk};
  b.object->setTranslation(center);
  b.object->computeAABB();
  auto& stored = boxes_.emplace(id, std::move(b)).first->second;
  stored.object->setUserData(&stored.tag);
  manager_->registerObject(stored.object.get());  // inserts into the tree: no rebuild needed
  return id;
}

CollisionScene::Box& CollisionScene::box(int id) {
  auto it = boxes_.find(id);
  if (it == boxes_.end()) throw InputError("box id " + std::to_string(id) + ": no such box");
  return it->second;
}

void CollisionScene::move_box(int id, const Eigen::Vector3d& center) {
  if (!center.allFinite()) throw InputError("box center: every entry must be finite");
  Box& b = box(id);
  b.object->setTranslation(center);
  b.object->computeAABB();
  manager_->update(b.object.get());
}

void CollisionScene::move_boxes(const std::vector<BoxMove>& moves) {
  for (const BoxMove& m : moves) {
    if (!m.center.allFinite()) throw InputError("box center: every entry must be finite");
    box(m.id);  // checks every id before anything moves
  }
  std::vector<fcl::CollisionObjectd*> moved;
  moved.reserve(moves.size());
  for (const BoxMove& m : moves) {
    Box& b = box(m.id);
    b.object->setTranslation(m.center);
    b.object->computeAABB();
    b.tag = m.tag;
    moved.push_back(b.object.get());
  }
  manager_->update(moved);
}

void CollisionScene::remove_box(int id) {
  Box& b = box(id);
  manager_->unregisterObject(b.object.get());
  boxes_.erase(id);
}

std::vector<std::unique_ptr<fcl::CollisionObjectd>> CollisionScene::link_objects(
    const Eigen::Isometry3d& base, const Eigen::VectorXd& q) const {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> out;
  const std::vector<LinkCapsule> capsules = arm_->capsules(q);
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const Eigen::Vector3d a = base * capsules[i].a;
    const Eigen::Vector3d b = base * capsules[i].b;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
    t.translation() = 0.5 * (a + b);
    out.push_back(std::make_unique<fcl::CollisionObjectd>(link_geometries_[i], t));
  }
  return out;
}

bool CollisionScene::is_collision_free(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                       int ignore_tag) const {
  const auto links = link_objects(base, q);
  for (std::size_t i = 0; i < links.size(); ++i) {
    CollideQuery query{i + 1 == links.size() ? ignore_tag : kNoTag};
    manager_->collide(links[i].get(), &query, collide_callback);
    if (query.hit) return false;
  }
  const BoxDescription& body = arm_->description().servicer_body;
  const fcl::CollisionObjectd body_object(body_geometry_, base * Eigen::Translation3d(body.center));
  fcl::CollisionRequestd request;
  for (std::size_t i = static_cast<std::size_t>(arm_->first_capsule_checked_against_body());
       i < links.size(); ++i) {
    fcl::CollisionResultd result;
    if (fcl::collide(links[i].get(), &body_object, request, result) > 0) return false;
  }
  return true;
}

double CollisionScene::distance(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                int ignore_tag) const {
  const auto links = link_objects(base, q);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < links.size() && best > 0.0; ++i) {
    DistanceQuery query{i + 1 == links.size() ? ignore_tag : kNoTag};
    manager_->distance(links[i].get(), &query, distance_callback);
    best = std::min(best, query.best);
  }
  return best;
}

std::vector<CollisionScene::Bounds> CollisionScene::bounds() const {
  std::vector<Bounds> out;
  out.reserve(boxes_.size());
  for (const auto& [id, b] : boxes_) {
    const Eigen::Vector3d c = b.object->getTranslation();
    out.push_back({Eigen::AlignedBox3d(c - b.half, c + b.half), b.tag});
  }
  return out;
}

bool CollisionScene::body_collides(const Eigen::Isometry3d& base) const {
  const BoxDescription& body = arm_->description().servicer_body;
  fcl::CollisionObjectd probe(body_geometry_, base * Eigen::Translation3d(body.center));
  CollideQuery query{kNoTag};
  manager_->collide(&probe, &query, collide_callback);
  return query.hit;
}

}  // namespace kin_core
