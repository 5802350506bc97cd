#include "sim/assets/rest_poses.h"

#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <numbers>

#include "core/io.h"
#include "core/rng.h"

namespace simip::sim {
namespace {

constexpr int kDrops = 48;
constexpr int kMaxSteps = 1200;
constexpr int kRestSteps = 30;  // consecutive slow steps that count as rest
constexpr double kTiltBinDeg = 15.0;
constexpr double kHeightBinM = 0.004;
constexpr char kCacheVersion[] = "rest-1";

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

Eigen::Matrix3d Ei(const btMatrix3x3& m) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = m[r][c];
  return R;
}

// A uniformly random rotation (Shoemake).
Eigen::Matrix3d RandomRotation(Rng& rng) {
  const double u1 = rng.Uniform(0, 1), u2 = rng.Uniform(0, 2 * std::numbers::pi),
               u3 = rng.Uniform(0, 2 * std::numbers::pi);
  const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(u3), std::sqrt(1 - u1) * std::sin(u2),
                             std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3));
  return q.normalized().toRotationMatrix();
}

// The rotation with its turn about world z taken out: the object's x axis (or y, if x points up)
// brought into the x-z plane.
Eigen::Matrix3d WithoutYaw(const Eigen::Matrix3d& R) {
  Eigen::Vector3d a = R.col(0);
  if (std::hypot(a.x(), a.y()) < 1e-6) a = R.col(1);
  const double yaw = std::atan2(a.y(), a.x());
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
}

std::string CachePath(const MeshModel& m) {
  std::string key = m.visual.sha256 + "|" + kCacheVersion + "|" + m.collision + "|" +
                    std::to_string(m.parts.size()) + "|" + std::to_string(m.scale);
  for (int i = 0; i < 9; ++i) {
    key += '|';  // (not `"|" + …`: a GCC 12 -Wrestrict false positive)
    key += std::to_string(m.R_up(i / 3, i % 3));
  }
  return ConvexCacheDir() + "/" + Sha256Hex(key) + ".rest";
}

bool ReadCache(const std::string& path, std::vector<RestPose>& out) {
  std::string b;
  try {
    b = ReadFile(path);
  } catch (...) {
    return false;
  }
  constexpr size_t kEach = 12 * sizeof(double);
  if (b.empty() || b.size() % kEach != 0) return false;
  out.clear();
  for (size_t at = 0; at < b.size(); at += kEach) {
    double v[12];
    std::memcpy(v, b.data() + at, kEach);
    RestPose p;
    for (int i = 0; i < 9; ++i) p.R(i / 3, i % 3) = v[i];
    p.tilt_deg = v[9];
    p.height_m = v[10];
    p.fraction = v[11];
    out.push_back(p);
  }
  return true;
}

void WriteCache(const std::string& path, const std::vector<RestPose>& poses) {
  std::string b;
  for (const auto& p : poses) {
    double v[12];
    for (int i = 0; i < 9; ++i) v[i] = p.R(i / 3, i % 3);
    v[9] = p.tilt_deg;
    v[10] = p.height_m;
    v[11] = p.fraction;
    b.append(reinterpret_cast<const char*>(v), sizeof v);
  }
  try {
    MakeDirs(ConvexCacheDir());
    WriteFileAtomic(path, b);
  } catch (...) {
  }
}

// One drop: the object at orientation R_WO, its lowest point 2 cm above the plane.
Eigen::Matrix3d Drop(const MeshModel& m, const Eigen::Matrix3d& R_WO) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, 0, -9.81));
  btStaticPlaneShape plane(btVector3(0, 0, 1), 0);
  btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &plane));
  ground.setFriction(0.8);
  world.addRigidBody(&ground);

  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.inertia_per_kg);
  Eigen::Matrix3d R_OB = eig.eigenvectors();
  if (R_OB.determinant() < 0) R_OB.col(2) = -R_OB.col(2);
  btCompoundShape compound;
  std::vector<std::unique_ptr<btConvexHullShape>> hulls;
  for (const auto& part : m.parts) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (const auto& p : part.points) hull->addPoint(Bt(R_OB.transpose() * (p - m.com)), false);
    hull->recalcLocalAabb();
    hull->setMargin(0.0003);
    btTransform t;
    t.setIdentity();
    compound.addChildShape(t, hull.get());
    hulls.push_back(std::move(hull));
  }
  double lowest = 1e9;
  for (const auto& p : m.hull_points) lowest = std::min(lowest, (R_WO * p).z());
  const Eigen::Vector3d com_W = R_WO * m.com + Eigen::Vector3d(0, 0, 0.02 - lowest);
  const Eigen::Matrix3d R_WB = R_WO * R_OB;
  btTransform X;
  X.setIdentity();
  X.setBasis(btMatrix3x3(R_WB(0, 0), R_WB(0, 1), R_WB(0, 2), R_WB(1, 0), R_WB(1, 1), R_WB(1, 2),
                         R_WB(2, 0), R_WB(2, 1), R_WB(2, 2)));
  X.setOrigin(Bt(com_W));
  btDefaultMotionState ms(X);
  const Eigen::Vector3d moments = eig.eigenvalues().cwiseMax(1e-9);
  btRigidBody::btRigidBodyConstructionInfo info(1.0, &ms, &compound, Bt(moments));
  info.m_friction = 0.7;
  info.m_rollingFriction = 0.002;
  info.m_spinningFriction = 0.002;
  info.m_restitution = 0.05;
  info.m_linearDamping = 0.04;
  info.m_angularDamping = 0.1;
  btRigidBody body(info);
  body.setActivationState(DISABLE_DEACTIVATION);
  world.addRigidBody(&body);
  int slow = 0;
  for (int s = 0; s < kMaxSteps && slow < kRestSteps; ++s) {
    world.stepSimulation(1.0 / 240.0, 0, 1.0 / 240.0);
    const bool still =
        body.getLinearVelocity().length() < 0.005 && body.getAngularVelocity().length() < 0.05;
    slow = still ? slow + 1 : 0;
  }
  world.removeRigidBody(&body);
  world.removeRigidBody(&ground);
  return Ei(body.getWorldTransform().getBasis()) * R_OB.transpose();
}

}  // namespace

std::vector<RestPose> FindRestPoses(const MeshModel& m) {
  const std::string cache = CachePath(m);
  std::vector<RestPose> out;
  if (ReadCache(cache, out)) return out;
  Rng rng(0x5E57);
  struct Bin {
    RestPose first;
    int count = 0;
  };
  std::map<std::pair<int, int>, Bin> bins;
  std::vector<std::pair<int, int>> order;
  for (int d = 0; d < kDrops; ++d) {
    const Eigen::Matrix3d R = WithoutYaw(Drop(m, RandomRotation(rng)));
    const Eigen::Vector3d up_U = m.R_up * (R.transpose() * Eigen::Vector3d::UnitZ());
    const double tilt = std::acos(std::clamp(up_U.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    double lo = 1e9, hi = -1e9;
    for (const auto& p : m.hull_points) {
      const double z = (R * p).z();
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
    const std::pair<int, int> key{static_cast<int>(std::lround(tilt / kTiltBinDeg)),
                                  static_cast<int>(std::lround((hi - lo) / kHeightBinM))};
    Bin& b = bins[key];
    if (b.count++ == 0) {
      b.first.R = R;
      b.first.tilt_deg = tilt;
      b.first.height_m = hi - lo;
      order.push_back(key);
    }
  }
  for (const auto& key : order) {
    RestPose p = bins[key].first;
    p.fraction = static_cast<double>(bins[key].count) / kDrops;
    out.push_back(p);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const RestPose& a, const RestPose& b) { return a.fraction > b.fraction; });
  WriteCache(cache, out);
  return out;
}

}  // namespace simip::sim
