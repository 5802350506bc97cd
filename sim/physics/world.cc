#include "sim/physics/world.h"

#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>

#include "sim/spec/box_geometry.h"

namespace simip::sim {
namespace {

constexpr double kTableThickness = 0.04;
constexpr int kTubeSegments = 16;
constexpr double kMeshMargin = 0.0003;  // of a mesh's convex parts, m

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d Ei(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

btTransform Bt(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d R = X.linear();
  btMatrix3x3 m(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  return btTransform(m, Bt(Eigen::Vector3d(X.translation())));
}

Eigen::Isometry3d Ei(const btTransform& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btMatrix3x3& m = t.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = m[r][c];
  }
  X.translation() = Ei(t.getOrigin());
  return X;
}

Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

Eigen::Isometry3d RotZ(double yaw_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

double Deg(double d) { return d * std::numbers::pi / 180.0; }

/// Centre of mass in the object frame O.
Eigen::Vector3d CenterOfMass(const AssetDef& a) {
  switch (a.shape) {
    case ShapeKind::kTube: {
      const double ri = a.radius - a.wall;
      const double m_wall = (a.radius * a.radius - ri * ri) * (a.height - a.bottom);
      const double m_bottom = a.radius * a.radius * a.bottom;
      const double z =
          (m_wall * (a.bottom + a.height) / 2 + m_bottom * a.bottom / 2) / (m_wall + m_bottom);
      return Eigen::Vector3d(0, 0, z);
    }
    default:
      return a.LocalBounds().center();
  }
}

}  // namespace

struct World::Impl {
  struct Body {
    const AssetDef* asset = nullptr;
    std::string name;
    int id = 0;
    btRigidBody* rb = nullptr;
    Eigen::Isometry3d X_OB = Eigen::Isometry3d::Identity();  // body (COM) frame in O
  };

  WorldOptions opt;
  const AssetCatalogue* catalogue = nullptr;
  std::string box_name;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> motion_states;
  std::vector<std::unique_ptr<btRigidBody>> rigid_bodies;
  std::vector<Body> bodies;  // box first, then objects
  btRigidBody* table = nullptr;
  btRigidBody* gripper = nullptr;           // created on the first MoveGripper
  std::unique_ptr<btFixedConstraint> grip;  // what the gripper holds
  int steps = 0;

  ~Impl() {
    if (grip) world.removeConstraint(grip.get());
    for (auto& rb : rigid_bodies) world.removeRigidBody(rb.get());
  }

  btCollisionShape* Keep(btCollisionShape* s) {
    s->setMargin(opt.margin);
    shapes.emplace_back(s);
    return s;
  }

  btRigidBody* AddRigid(btCollisionShape* shape, double mass, const btTransform& X, double friction,
                        double rolling, double restitution,
                        const Eigen::Vector3d* principal_inertia = nullptr) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    if (mass > 0 && principal_inertia) inertia = Bt(Eigen::Vector3d(mass * *principal_inertia));
    auto* ms = new btDefaultMotionState(X);
    motion_states.emplace_back(ms);
    btRigidBody::btRigidBodyConstructionInfo info(mass, ms, shape, inertia);
    info.m_friction = friction;
    info.m_rollingFriction = rolling;
    info.m_spinningFriction = opt.spinning_friction;
    info.m_restitution = restitution;
    info.m_linearDamping = opt.linear_damping;
    info.m_angularDamping = opt.angular_damping;
    auto* rb = new btRigidBody(info);
    rigid_bodies.emplace_back(rb);
    if (mass > 0) rb->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(rb);
    return rb;
  }

  /// A mesh's convex parts in its principal-axes frame at the centre of mass (uniform density);
  /// X_OB and the principal moments per kg returned. The parts' margin is kept small because
  /// a hull's margin lies outside its points.
  btCollisionShape* MakeMeshShape(const MeshModel& mesh, Eigen::Isometry3d& X_OB,
                                  Eigen::Vector3d& moments) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mesh.inertia_per_kg);
    Eigen::Matrix3d R = eig.eigenvectors();
    if (R.determinant() < 0) R.col(2) = -R.col(2);
    moments = eig.eigenvalues().cwiseMax(1e-9);
    X_OB = Eigen::Isometry3d::Identity();
    X_OB.linear() = R;
    X_OB.translation() = mesh.com;
    auto* compound = new btCompoundShape();
    Keep(compound);
    for (const ConvexPart& part : mesh.parts) {
      auto* hull = new btConvexHullShape();
      for (const auto& p : part.points)
        hull->addPoint(Bt(Eigen::Vector3d(R.transpose() * (p - mesh.com))), false);
      hull->recalcLocalAabb();
      shapes.emplace_back(hull);
      hull->setMargin(kMeshMargin);
      btTransform t;
      t.setIdentity();
      compound->addChildShape(t, hull);
    }
    return compound;
  }

  /// Collision shape of an asset in its body frame (COM at origin); X_OB returned.
  btCollisionShape* MakeShape(const AssetDef& a, Eigen::Isometry3d& X_OB) {
    X_OB = Translation(0, 0, 0);
    X_OB.translation() = a.is_box() ? Eigen::Vector3d::Zero() : CenterOfMass(a);
    const Eigen::Vector3d c = X_OB.translation();
    switch (a.shape) {
      case ShapeKind::kBox:
        return Keep(new btBoxShape(Bt(Eigen::Vector3d(a.size / 2))));
      case ShapeKind::kCylinder:
        return Keep(new btCylinderShapeZ(btVector3(a.radius, a.radius, a.height / 2)));
      case ShapeKind::kSphere:
        return Keep(new btSphereShape(a.radius));
      case ShapeKind::kTube: {
        auto* compound = new btCompoundShape();
        Keep(compound);
        const double wall_h = a.height - a.bottom;
        const double rm = a.radius - a.wall / 2;
        const double seg_w = 2 * rm * std::tan(std::numbers::pi / kTubeSegments) * 1.08;
        auto* seg = Keep(new btBoxShape(btVector3(a.wall / 2, seg_w / 2, wall_h / 2)));
        for (int i = 0; i < kTubeSegments; ++i) {
          const double th = 2 * std::numbers::pi * i / kTubeSegments;
          btTransform t;
          t.setIdentity();
          t.setRotation(btQuaternion(btVector3(0, 0, 1), th));
          t.setOrigin(
              btVector3(rm * std::cos(th), rm * std::sin(th), a.bottom + wall_h / 2 - c.z()));
          compound->addChildShape(t, seg);
        }
        auto* floor = Keep(new btCylinderShapeZ(btVector3(a.radius, a.radius, a.bottom / 2)));
        btTransform t;
        t.setIdentity();
        t.setOrigin(btVector3(0, 0, a.bottom / 2 - c.z()));
        compound->addChildShape(t, floor);
        return compound;
      }
      case ShapeKind::kCompartmentBox: {
        auto* compound = new btCompoundShape();
        Keep(compound);
        for (const BoxPiece& p : BoxPieces(a)) {
          auto* piece = Keep(new btBoxShape(Bt(Eigen::Vector3d(p.size / 2))));
          btTransform t;
          t.setIdentity();
          t.setOrigin(Bt(Eigen::Vector3d(p.center)));
          compound->addChildShape(t, piece);
        }
        return compound;
      }
      case ShapeKind::kMesh:
        break;  // AddBody
    }
    throw std::logic_error("unknown shape");
  }

  void AddBody(const AssetDef& a, const std::string& name, const Eigen::Isometry3d& X_WO,
               bool is_static) {
    Body b;
    b.asset = &a;
    b.name = name;
    b.id = static_cast<int>(bodies.size()) + 1;
    Eigen::Vector3d moments = Eigen::Vector3d::Zero();
    const bool mesh = a.shape == ShapeKind::kMesh;
    btCollisionShape* shape = mesh ? MakeMeshShape(*a.mesh, b.X_OB, moments) : MakeShape(a, b.X_OB);
    b.rb = AddRigid(shape, is_static ? 0.0 : a.mass_kg, Bt(X_WO * b.X_OB), a.friction,
                    a.rolling_friction, a.restitution, mesh ? &moments : nullptr);
    bodies.push_back(b);
  }

  Eigen::Isometry3d PoseOf(const Body& b) const {
    return Ei(b.rb->getWorldTransform()) * b.X_OB.inverse();
  }
};

World::World(const SceneSpec& scene, const AssetCatalogue& catalogue, const WorldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.opt = options;
  m.catalogue = &catalogue;
  m.world.setGravity(btVector3(0, 0, -options.gravity));
  m.world.getSolverInfo().m_numIterations = 20;

  auto* table_shape =
      m.Keep(new btBoxShape(btVector3(kTableHalfXPhys, kTableHalfYPhys, kTableThickness / 2)));
  btTransform tt;
  tt.setIdentity();
  tt.setOrigin(btVector3(0, 0, -kTableThickness / 2));
  m.table = m.AddRigid(table_shape, 0.0, tt, 0.8, 0.002, 0.05);

  const AssetDef& box = catalogue.Get(scene.box.asset);
  m.box_name = scene.box.asset;
  const Eigen::Isometry3d X_WBox =
      Translation(scene.box.x, scene.box.y, 0) * RotZ(Deg(scene.box.yaw_deg));
  m.AddBody(box, box.name, X_WBox, /*is_static=*/true);

  // Objects are created in file order (ids stable); `in` targets are resolved in placement
  // order so a container's pose is known before its contents are put in it.
  std::map<std::string, Eigen::Isometry3d> placed;
  std::map<std::string, Eigen::Isometry3d> pose_of;
  for (const ObjectSpec* o : scene.PlacementOrder()) {
    const AssetDef& a = catalogue.Get(o->asset);
    const double gap = 0.0005;
    Eigen::Isometry3d X_WO;
    if (o->placed_xy) {
      X_WO = Translation(o->x, o->y, gap) * RotZ(Deg(o->yaw_deg)) * a.PoseOffset(o->vertical);
    } else if (const auto slash = o->in.find('/'); slash != std::string::npos) {
      const Compartment* comp = box.FindCompartment(o->in.substr(slash + 1));
      if (!comp) throw std::invalid_argument("unknown compartment " + o->in);
      const Eigen::Vector2d mid = (comp->min_m + comp->max_m) / 2;
      const Eigen::Vector2d ext = comp->max_m - comp->min_m;
      const Eigen::Vector2d he = a.FootprintHalfExtents(o->vertical);
      // Turn the object so its footprint fits the compartment if the given yaw does not.
      double yaw = scene.box.yaw_deg + o->yaw_deg;
      const bool fits0 = 2 * he.x() < ext.x() && 2 * he.y() < ext.y();
      const bool fits90 = 2 * he.y() < ext.x() && 2 * he.x() < ext.y();
      if (!a.round() && !fits0 && fits90) yaw += 90.0;
      if (!a.round() && std::fmod(std::abs(o->yaw_deg), 90.0) != 0.0) yaw -= o->yaw_deg;
      const Eigen::Vector3d p_W = X_WBox * Eigen::Vector3d(mid.x(), mid.y(), box.bottom + gap);
      X_WO = Translation(p_W.x(), p_W.y(), p_W.z()) * RotZ(Deg(yaw)) * a.PoseOffset(o->vertical);
    } else {
      const auto it = pose_of.find(o->in);
      if (it == pose_of.end()) throw std::invalid_argument("unplaced container " + o->in);
      const AssetDef& ca = catalogue.Get(scene.FindObject(o->in)->asset);
      const Eigen::Vector3d p_W =
          it->second * ca.X_OC() * Eigen::Vector3d(0, 0, ca.cavity_floor() + gap);
      X_WO = Translation(p_W.x(), p_W.y(), p_W.z()) * RotZ(Deg(o->yaw_deg)) *
             a.PoseOffset(o->vertical);
    }
    pose_of[o->name] = X_WO;
  }
  for (const ObjectSpec& o : scene.objects) {
    m.AddBody(catalogue.Get(o.asset), o.name, pose_of.at(o.name), /*is_static=*/false);
  }
}

World::~World() = default;

void World::Step(int n) {
  for (int i = 0; i < n; ++i) {
    impl_->world.stepSimulation(1.0 / impl_->opt.step_hz, 1, 1.0 / impl_->opt.step_hz);
    ++impl_->steps;
  }
}

int World::steps_taken() const { return impl_->steps; }

SettleResult World::Settle() { return Settle(impl_->opt.settle_max_steps); }

SettleResult World::Settle(int max_steps) {
  const WorldOptions& o = impl_->opt;
  SettleResult r;
  int quiet = 0;
  while (r.steps < max_steps) {
    Step(1);
    ++r.steps;
    bool all_quiet = true;
    for (const auto& b : impl_->bodies) {
      if (b.rb->getInvMass() == 0) continue;
      if (b.rb->getLinearVelocity().length() > o.settle_lin_vel ||
          b.rb->getAngularVelocity().length() > o.settle_ang_vel) {
        all_quiet = false;
        break;
      }
    }
    quiet = all_quiet ? quiet + 1 : 0;
    if (r.steps >= o.settle_min_steps && quiet >= o.settle_quiet_steps) {
      r.settled = true;
      break;
    }
  }
  return r;
}

const std::string& World::box_name() const { return impl_->box_name; }
const AssetCatalogue& World::catalogue() const { return *impl_->catalogue; }
int World::num_bodies() const { return static_cast<int>(impl_->bodies.size()); }

int World::FindBody(const std::string& name) const {
  for (size_t i = 0; i < impl_->bodies.size(); ++i) {
    if (impl_->bodies[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const AssetDef& World::asset(int body) const { return *impl_->bodies.at(body).asset; }
Eigen::Isometry3d World::Pose(int body) const { return impl_->PoseOf(impl_->bodies.at(body)); }

Eigen::Vector3d World::LinearVelocity(int body) const {
  return Ei(impl_->bodies.at(body).rb->getLinearVelocity());
}
Eigen::Vector3d World::AngularVelocity(int body) const {
  return Ei(impl_->bodies.at(body).rb->getAngularVelocity());
}

void World::MoveGripper(const Eigen::Isometry3d& X_WG) {
  Impl& m = *impl_;
  const btTransform t = Bt(X_WG);
  if (!m.gripper) {
    // A kinematic point that collides with nothing (group and mask 0): only the constraint acts.
    auto* shape = m.Keep(new btSphereShape(0.002));
    auto* ms = new btDefaultMotionState(t);
    m.motion_states.emplace_back(ms);
    btRigidBody::btRigidBodyConstructionInfo info(0.0, ms, shape, btVector3(0, 0, 0));
    m.gripper = new btRigidBody(info);
    m.rigid_bodies.emplace_back(m.gripper);
    m.gripper->setCollisionFlags(m.gripper->getCollisionFlags() |
                                 btCollisionObject::CF_KINEMATIC_OBJECT |
                                 btCollisionObject::CF_NO_CONTACT_RESPONSE);
    m.gripper->setActivationState(DISABLE_DEACTIVATION);
    m.world.addRigidBody(m.gripper, 0, 0);
  }
  m.gripper->getMotionState()->setWorldTransform(t);
  if (!m.grip) {
    // Free: it jumps; held: Bullet takes its velocity from this step's motion.
    m.gripper->setWorldTransform(t);
    m.gripper->setInterpolationWorldTransform(t);
  }
}

Eigen::Isometry3d World::GripperPose() const {
  if (!impl_->gripper) return Eigen::Isometry3d::Identity();
  btTransform t;
  impl_->gripper->getMotionState()->getWorldTransform(t);
  return Ei(t);
}

void World::AttachGripper(int body, double break_impulse) {
  Impl& m = *impl_;
  DetachGripper();
  if (!m.gripper) MoveGripper(Eigen::Isometry3d::Identity());
  btRigidBody* rb = m.bodies.at(body).rb;
  btTransform g;
  m.gripper->getMotionState()->getWorldTransform(g);
  m.gripper->setWorldTransform(g);
  m.gripper->setInterpolationWorldTransform(g);
  m.gripper->setLinearVelocity(btVector3(0, 0, 0));
  m.gripper->setAngularVelocity(btVector3(0, 0, 0));
  // Frames in each body's own (centre-of-mass) frame: the gripper frame, where it is now.
  btTransform in_a;
  in_a.setIdentity();
  const btTransform in_b = rb->getWorldTransform().inverse() * g;
  m.grip = std::make_unique<btFixedConstraint>(*m.gripper, *rb, in_a, in_b);
  m.grip->setBreakingImpulseThreshold(break_impulse);
  m.world.addConstraint(m.grip.get(), /*disableCollisionsBetweenLinkedBodies=*/true);
  rb->activate(true);
}

void World::DetachGripper() {
  Impl& m = *impl_;
  if (!m.grip) return;
  m.world.removeConstraint(m.grip.get());
  m.grip.reset();
}

bool World::GripperHolds() const { return impl_->grip && impl_->grip->isEnabled(); }

bool World::InContact(int body, const std::vector<int>& ignore) const {
  const btRigidBody* rb = impl_->bodies.at(body).rb;
  btDispatcher* d = impl_->world.getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* mf = d->getManifoldByIndexInternal(i);
    if (mf->getBody0() != rb && mf->getBody1() != rb) continue;
    const btCollisionObject* other = mf->getBody0() == rb ? mf->getBody1() : mf->getBody0();
    bool ignored = false;
    for (int k : ignore) ignored |= impl_->bodies.at(k).rb == other;
    if (ignored) continue;
    for (int k = 0; k < mf->getNumContacts(); ++k) {
      if (mf->getContactPoint(k).getDistance() <= 0.001) return true;
    }
  }
  return false;
}

double World::dt() const { return 1.0 / impl_->opt.step_hz; }

namespace {

/// Signed distance (m) from a world point to a collision object's true surface (negative
/// inside): convex shapes through GJK/EPA, compounds as the nearest child.
double SignedDistance(const btCollisionShape* shape, const btTransform& X, const btVector3& p) {
  if (shape->isCompound()) {
    const auto* c = static_cast<const btCompoundShape*>(shape);
    double best = 1e9;
    for (int i = 0; i < c->getNumChildShapes(); ++i) {
      best = std::min(best, SignedDistance(c->getChildShape(i), X * c->getChildTransform(i), p));
    }
    return best;
  }
  if (!shape->isConvex()) return 0.0;
  btGjkEpaSolver2::sResults r;
  return btGjkEpaSolver2::SignedDistance(p, 0, static_cast<const btConvexShape*>(shape), X, r);
}

}  // namespace

RayHit World::RayDown(double x, double y, const std::vector<int>& ignore) const {
  // Bullet's two convex ray casts fail differently: the default sub-simplex cast is off by
  // millimetres on boxes (a compartment floor reported above a container's floor standing on
  // it), the GJK cast misses thin cylinders (a container's floor disc) at some angles. Per
  // object, the GJK hit is taken where there is one, else the sub-simplex hit if the point it
  // reports lies on the object (within 1 mm: the sub-simplex cast also reports hits beside a
  // box's edge); the nearest object wins.
  const btVector3 from(x, y, 2.0), to(x, y, -0.1);
  std::map<const btCollisionObject*, std::pair<double, btVector3>> best_of;
  for (const bool gjk : {true, false}) {
    btCollisionWorld::AllHitsRayResultCallback cb(from, to);
    if (gjk) cb.m_flags |= btTriangleRaycastCallback::kF_UseGjkConvexCastRaytest;
    impl_->world.rayTest(from, to, cb);
    std::map<const btCollisionObject*, std::pair<double, btVector3>> mine;
    for (int i = 0; i < cb.m_collisionObjects.size(); ++i) {
      const btCollisionObject* o = cb.m_collisionObjects[i];
      const double f = cb.m_hitFractions[i];
      auto it = mine.find(o);
      if (it == mine.end() || f < it->second.first) mine[o] = {f, cb.m_hitPointWorld[i]};
    }
    for (const auto& [o, hit] : mine) {
      if (best_of.count(o)) continue;
      if (!gjk && std::abs(SignedDistance(o->getCollisionShape(), o->getWorldTransform(),
                                          hit.second)) > 0.001) {
        continue;
      }
      best_of[o] = hit;
    }
  }
  RayHit out;
  double best = 2.0;
  for (const auto& [o, hit] : best_of) {
    int body = -1;
    for (size_t k = 0; k < impl_->bodies.size(); ++k) {
      if (impl_->bodies[k].rb == o) body = static_cast<int>(k);
    }
    if (body < 0 && o != impl_->table) continue;
    if (body >= 0 && std::find(ignore.begin(), ignore.end(), body) != ignore.end()) continue;
    // Ties (a body standing on another): the body listed later in the world wins
    // deterministically only through the fraction; equal fractions keep the first.
    if (hit.first >= best) continue;
    best = hit.first;
    out.body = body;
    out.table = body < 0;
    out.p_W = Ei(hit.second);
  }
  return out;
}

std::vector<BodyState> World::State() const {
  std::vector<BodyState> out;
  for (const auto& b : impl_->bodies) {
    BodyState s;
    s.name = b.name;
    s.asset = b.asset->name;
    s.id = b.id;
    s.cls = b.asset->cls;
    s.X_WO = impl_->PoseOf(b);
    s.is_box = b.asset->is_box();
    s.lin_speed = b.rb->getLinearVelocity().length();
    s.ang_speed = b.rb->getAngularVelocity().length();
    out.push_back(s);
  }
  ClassifyContainment(out, *impl_->catalogue);
  return out;
}

const BodyState* FindBody(const std::vector<BodyState>& states, const std::string& name) {
  for (const auto& b : states) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

std::vector<std::string> CarriedWith(const std::vector<BodyState>& states,
                                     const std::string& name) {
  std::vector<std::string> out = {name};
  auto in = [&](const std::string& n) { return std::find(out.begin(), out.end(), n) != out.end(); };
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& s : states) {
      if (!in(s.name) && in(s.container)) {
        out.push_back(s.name);
        grew = true;
      }
    }
  }
  return out;
}

std::vector<int> CarriedBodies(const std::vector<BodyState>& states, int body) {
  std::vector<int> out;
  std::vector<bool> in(states.size(), false);
  in.at(static_cast<size_t>(body)) = true;
  for (bool grew = true; grew;) {
    grew = false;
    for (size_t i = 0; i < states.size(); ++i) {
      const int c = states[i].container_body;
      if (!in[i] && c >= 0 && in[static_cast<size_t>(c)]) {
        in[i] = true;
        out.push_back(static_cast<int>(i));
        grew = true;
      }
    }
  }
  return out;
}

void ClassifyContainment(std::vector<BodyState>& states, const AssetCatalogue& catalogue) {
  const BodyState* box = nullptr;
  for (const auto& s : states) {
    if (s.is_box) box = &s;
  }
  for (auto& s : states) {
    if (s.is_box) continue;
    const AssetDef& a = catalogue.Get(s.asset);
    const Eigen::Vector3d c_W = s.X_WO * a.LocalBounds().center();
    s.on_table = c_W.z() > -0.02 && std::abs(c_W.x()) < kTableHalfXPhys &&
                 std::abs(c_W.y()) < kTableHalfYPhys;
    // Vertical: the asset's long (x) axis points more up than sideways.
    if (a.has_vertical && a.shape == ShapeKind::kMesh) {
      // The pose whose up (in O) is nearer to where world up now points in O.
      const Eigen::Vector3d up_O = s.X_WO.linear().transpose() * Eigen::Vector3d::UnitZ();
      const auto along = [&](bool v) {
        return (a.PoseOffset(v).linear().transpose() * Eigen::Vector3d::UnitZ()).dot(up_O);
      };
      s.vertical = along(true) > along(false);
    } else if (a.has_vertical) {
      s.vertical = std::abs((s.X_WO.linear() * Eigen::Vector3d::UnitX()).z()) > 0.7071;
    }
    s.inside_box = false;
    s.container.clear();
    s.container_body = -1;
    if (box) {
      const AssetDef& ba = catalogue.Get(box->asset);
      const Eigen::Vector3d p_B = box->X_WO.inverse() * c_W;
      const double ix = ba.size.x() / 2 - ba.wall, iy = ba.size.y() / 2 - ba.wall;
      if (std::abs(p_B.x()) < ix && std::abs(p_B.y()) < iy && p_B.z() < ba.size.z() + 0.02 &&
          p_B.z() > 0) {
        s.inside_box = true;
        for (const auto& comp : ba.compartments) {
          if (p_B.x() > comp.min_m.x() && p_B.x() < comp.max_m.x() && p_B.y() > comp.min_m.y() &&
              p_B.y() < comp.max_m.y()) {
            s.container = box->name + "/" + comp.name;
          }
        }
      }
    }
    // Inside a container object: centre within its inner radius, bottom on or above its floor
    // (so a bowl holding a cup is not "in" the cup) and centre below its rim plus half our own
    // height; the innermost (smallest) container wins.
    const double half_h = a.RestingHeight(s.vertical) / 2;
    double best_r = 1e9;
    for (const auto& t : states) {
      if (&t == &s || t.is_box) continue;
      const AssetDef& ta = catalogue.Get(t.asset);
      if (!ta.is_container()) continue;
      const Eigen::Isometry3d X_WC = t.X_WO * ta.X_OC();
      const Eigen::Vector3d p_T = X_WC.inverse() * c_W;
      const Eigen::Vector3d up_T = X_WC.linear().transpose() * Eigen::Vector3d::UnitZ();
      if (up_T.z() < 0.9) continue;  // tipped containers hold nothing
      if (std::hypot(p_T.x(), p_T.y()) < ta.inner_radius() &&
          p_T.z() - half_h > ta.cavity_floor() - 0.006 && p_T.z() < ta.cavity_rim() + half_h &&
          ta.inner_radius() < best_r) {
        best_r = ta.inner_radius();
        s.container = t.name;
        s.container_body = static_cast<int>(&t - states.data());
      }
    }
  }
  // Contents of something inside the box are inside the box.
  for (int pass = 0; pass < 4; ++pass) {
    for (auto& s : states) {
      for (const auto& t : states) {
        if (t.name == s.container && t.inside_box) s.inside_box = true;
      }
    }
  }
}

}  // namespace simip::sim
