#include "kin_core/collision_scene.hpp"

#include <algorithm>
#include <limits>

#include "kin_core/errors.hpp"

namespace kin_core {
namespace {

// Label of a scene box, stored in FCL's user data (the address of the label in Box).
const CollisionScene::BoxLabel& label_of(const fcl::CollisionObjectd* o) {
  return *static_cast<const CollisionScene::BoxLabel*>(o->getUserData());
}
int tag_of(const fcl::CollisionObjectd* o) { return label_of(o).tag; }

struct CollideQuery {
  int ignore_tag;
  bool hit = false;
};

// The broad-phase callbacks get the scene box first and the probe second: FCL's tree passes
// its leaf first, and so does CollisionScene's list (FCL leaves a probe's user data unset, so
// it cannot tell them apart).
bool collide_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<CollideQuery*>(data);
  const fcl::CollisionObjectd* scene = a;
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
  const fcl::CollisionObjectd* scene = a;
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

struct OverlapQuery {
  const std::vector<int>* tags;
  bool only;  // count only boxes tagged in `tags` (else: all but those)
  int lowest = -1;
};

bool overlap_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<OverlapQuery*>(data);
  const fcl::CollisionObjectd* scene = a;
  const CollisionScene::BoxLabel& label = label_of(scene);
  const bool listed = std::find(q->tags->begin(), q->tags->end(), label.tag) != q->tags->end();
  if (listed != q->only) return false;
  if (q->lowest >= 0 && label.id > q->lowest) return false;  // cannot lower the answer
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  if (fcl::collide(a, b, request, result) > 0) q->lowest = label.id;
  return false;  // every candidate is looked at: the answer is the lowest id, whatever the tree
}

bool overlap(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&a, &b, request, result) > 0;
}

// The rigid transform that takes FCL's capsule (axis z, centred) onto the segment a-b.
Eigen::Isometry3d capsule_pose(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
  t.translation() = 0.5 * (a + b);
  return t;
}

void place(fcl::CollisionObjectd& o, const Eigen::Isometry3d& t) {
  o.setTransform(t);
  o.computeAABB();  // FCL's broad phase reads the AABB, which setTransform does not update
}

const std::vector<int> kNoTags;

// False when a box (its bounding sphere: centre c, radius s) and the capsule a-b of radius r
// cannot overlap: most pairs, decided without FCL's exact test.
bool may_touch(const Eigen::Vector3d& c, double s, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  const double reach = s + r;
  return (a + t * ab - c).squaredNorm() <= reach * reach;
}

void check_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  if (!center.allFinite()) throw InputError("box center: every entry must be finite");
  if (!size.allFinite() || (size.array() <= 0).any()) {
    throw InputError("box size: expected three positive lengths");
  }
}

}  // namespace

CollisionScene::CollisionScene(std::shared_ptr<const ArmModel> arm, BroadPhase broad_phase)
    : arm_(std::move(arm)),
      body_geometry_(std::make_shared<fcl::Boxd>(arm_->description().servicer_body.size)) {
  if (broad_phase == BroadPhase::kTree) manager_ = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  // A link's capsule has the same radius and length in every configuration: make it once.
  for (const LinkCapsule& c : arm_->capsules(Eigen::VectorXd::Zero(arm_->dof()))) {
    link_geometries_.push_back(std::make_shared<fcl::Capsuled>(c.radius, (c.b - c.a).norm()));
  }
}

int CollisionScene::add_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, int tag) {
  check_box(center, size);
  const int id = next_id_++;
  const Eigen::Vector3d shrunk = shrunk_box_size(size);
  auto geometry = std::make_shared<fcl::Boxd>(shrunk);
  Box b{std::make_unique<fcl::CollisionObjectd>(geometry), {id, tag}, 0.5 * shrunk};
  b.object->setTranslation(center);
  b.object->computeAABB();
  auto& stored = boxes_.emplace(id, std::move(b)).first->second;
  stored.object->setUserData(&stored.label);
  if (manager_) manager_->registerObject(stored.object.get());  // inserts into the tree: no rebuild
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
  if (manager_) manager_->update(b.object.get());
}

void CollisionScene::move_boxes(const std::vector<BoxMove>& moves) {
  std::vector<Box*> boxes;  // every id and centre is checked before anything moves
  boxes.reserve(moves.size());
  for (const BoxMove& m : moves) {
    if (!m.center.allFinite()) throw InputError("box center: every entry must be finite");
    boxes.push_back(&box(m.id));
  }
  std::vector<fcl::CollisionObjectd*> moved;
  moved.reserve(moves.size());
  for (std::size_t i = 0; i < moves.size(); ++i) {
    Box& b = *boxes[i];
    b.object->setTranslation(moves[i].center);
    b.object->computeAABB();
    b.label.tag = moves[i].tag;
    moved.push_back(b.object.get());
  }
  if (manager_) manager_->update(moved);
}

void CollisionScene::remove_box(int id) {
  Box& b = box(id);
  if (manager_) manager_->unregisterObject(b.object.get());
  boxes_.erase(id);
}

GraspedModule GraspedModule::held_at(const ArmModel& arm, const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                     const Eigen::Vector3d& center, const Eigen::Vector3d& size, int tag) {
  check_box(center, size);
  GraspedModule g;
  g.pose_in_tool = (base * arm.forward(q)).inverse() * Eigen::Translation3d(center);
  g.size = size;
  g.tag = tag;
  return g;
}

void GraspedModule::check() const {
  if (!size.allFinite() || (size.array() <= 0).any()) {
    throw InputError("grasped module size: expected three positive lengths");
  }
  const Eigen::Matrix3d r = pose_in_tool.linear();
  if (!pose_in_tool.matrix().allFinite() || !(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      r.determinant() < 0) {
    throw InputError("grasped module pose_in_tool: expected a finite rigid transform");
  }
}

ArmCollisionProbe::ArmCollisionProbe(const ArmModel& arm, MotionContacts contacts) : contacts_(std::move(contacts)) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(arm.dof());
  const std::vector<LinkCapsule> capsules = arm.capsules(zero);
  const std::vector<int>& segments = arm.capsule_segments();
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const LinkCapsule& c = capsules[i];
    const double length = (c.b - c.a).norm();
    links_.push_back(std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Capsuled>(c.radius, length)));
    if (segments[i] == arm.dof()) {
      tool_capsule_ = static_cast<int>(i);
      tool_stub_length_ = length - c.radius;
      if (tool_stub_length_ > 1e-9) {
        tool_stub_ = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Capsuled>(c.radius, tool_stub_length_));
      }
    }
  }
  if (contacts_.grasped) {
    contacts_.grasped->check();
    grasped_ = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Boxd>(shrunk_box_size(contacts_.grasped->size)));
  }
  body_ = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(arm.description().servicer_body.size));
}

void CollisionScene::collide_boxes(fcl::CollisionObjectd& object, void* data,
                                   fcl::CollisionCallBack<double> callback) const {
  if (manager_) {
    manager_->collide(&object, data, callback);
    return;
  }
  const fcl::AABBd& bounds = object.getAABB();
  for (const auto& [id, b] : boxes_) {
    if (b.object->getAABB().overlap(bounds) && callback(b.object.get(), &object, data)) return;
  }
}

void CollisionScene::distance_boxes(fcl::CollisionObjectd& object, void* data,
                                    fcl::DistanceCallBack<double> callback) const {
  if (manager_) {
    manager_->distance(&object, data, callback);
    return;
  }
  double dist = std::numeric_limits<double>::infinity();
  for (const auto& [id, b] : boxes_) {
    if (callback(b.object.get(), &object, data, dist)) return;
  }
}

int CollisionScene::tag(int id) const {
  auto it = boxes_.find(id);
  if (it == boxes_.end()) throw InputError("box id " + std::to_string(id) + ": no such box");
  return it->second.label.tag;
}

int CollisionScene::lowest_overlapping_box(fcl::CollisionObjectd& object, const std::vector<int>& tags,
                                           bool only) const {
  OverlapQuery query{&tags, only};
  collide_boxes(object, &query, overlap_callback);
  return query.lowest;
}

std::optional<Collision> CollisionScene::first_collision(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                                         const MotionContacts& contacts) const {
  ArmCollisionProbe probe(*arm_, contacts);
  return first_collision(base, q, probe);
}

std::optional<Collision> CollisionScene::first_collision(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                                         ArmCollisionProbe& probe) const {
  Eigen::Isometry3d gripper;
  const std::vector<LinkCapsule> capsules = arm_->capsules(q, gripper);
  if (capsules.size() != probe.links_.size()) throw InputError("probe: made for another arm");
  const std::vector<int>& touched = probe.contacts_.touched;
  const BoxDescription& body = arm_->description().servicer_body;
  place(*probe.body_, base * Eigen::Translation3d(body.center));
  const Eigen::Vector3d body_centre = base * body.center;
  const double body_sphere = 0.5 * body.size.norm();
  const auto box_hit = [this](int part, int id) {
    Collision c;
    c.part = part;
    c.obstacle = Collision::Obstacle::kBox;
    c.box_id = id;
    c.tag = boxes_.at(id).label.tag;
    return c;
  };
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const Eigen::Vector3d a = base * capsules[i].a;
    const Eigen::Vector3d b = base * capsules[i].b;
    fcl::CollisionObjectd& link = *probe.links_[i];
    place(link, capsule_pose(a, b));
    const bool tool = static_cast<int>(i) == probe.tool_capsule_;
    // The tool's whole capsule against the boxes of untouched modules; its stub against
    // the touched ones (its tip may enter them).
    int id = lowest_overlapping_box(link, tool ? touched : kNoTags, false);
    if (tool && probe.tool_stub_ && !touched.empty()) {
      const Eigen::Vector3d b_stub = b - capsules[i].radius * (b - a).normalized();
      place(*probe.tool_stub_, capsule_pose(a, b_stub));
      const int stub = lowest_overlapping_box(*probe.tool_stub_, touched, true);
      if (stub >= 0 && (id < 0 || stub < id)) id = stub;
    }
    if (id >= 0) return box_hit(static_cast<int>(i), id);
    if (static_cast<int>(i) >= arm_->first_capsule_checked_against_body() &&
        may_touch(body_centre, body_sphere, a, b, capsules[i].radius) && overlap(link, *probe.body_)) {
      Collision c;
      c.part = static_cast<int>(i);
      c.obstacle = Collision::Obstacle::kServicerBody;
      return c;
    }
  }
  if (probe.grasped_) {
    fcl::CollisionObjectd& held = *probe.grasped_;
    const Eigen::Isometry3d held_pose = base * gripper * probe.contacts_.grasped->pose_in_tool;
    place(held, held_pose);
    const Eigen::Vector3d held_centre = held_pose.translation();
    const double held_sphere = 0.5 * probe.contacts_.grasped->size.norm();
    const int id = lowest_overlapping_box(held, kNoTags, false);
    Collision c;
    if (id >= 0) c = box_hit(Collision::kGraspedPart, id);
    c.part = Collision::kGraspedPart;
    c.grasped_tag = probe.contacts_.grasped->tag;
    if (id >= 0) return c;
    if ((held_centre - body_centre).norm() <= held_sphere + body_sphere && overlap(held, *probe.body_)) {
      c.obstacle = Collision::Obstacle::kServicerBody;
      return c;
    }
    for (std::size_t i = 0; i < capsules.size(); ++i) {
      if (static_cast<int>(i) == probe.tool_capsule_) continue;  // the tool holds it
      const Eigen::Vector3d a = base * capsules[i].a;
      const Eigen::Vector3d b = base * capsules[i].b;
      if (may_touch(held_centre, held_sphere, a, b, capsules[i].radius) && overlap(held, *probe.links_[i])) {
        c.obstacle = Collision::Obstacle::kLink;
        c.link = static_cast<int>(i);
        return c;
      }
    }
  }
  return std::nullopt;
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
    collide_boxes(*links[i], &query, collide_callback);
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
    distance_boxes(*links[i], &query, distance_callback);
    best = std::min(best, query.best);
  }
  return best;
}

std::vector<CollisionScene::Bounds> CollisionScene::bounds() const {
  std::vector<Bounds> out;
  out.reserve(boxes_.size());
  for (const auto& [id, b] : boxes_) {
    const Eigen::Vector3d c = b.object->getTranslation();
    out.push_back({Eigen::AlignedBox3d(c - b.half, c + b.half), b.label.tag});
  }
  return out;
}

bool CollisionScene::body_collides(const Eigen::Isometry3d& base) const {
  const BoxDescription& body = arm_->description().servicer_body;
  fcl::CollisionObjectd probe(body_geometry_, base * Eigen::Translation3d(body.center));
  CollideQuery query{kNoTag};
  collide_boxes(probe, &query, collide_callback);
  return query.hit;
}

}  // namespace kin_core
