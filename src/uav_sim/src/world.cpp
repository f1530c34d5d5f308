// ODE corridor world: geoms for floor, walls, static obstacles and moving obstacles, and the
// vehicle-vs-world contact generation with soft contacts.
#include "uav_sim/world.hpp"

#include "random.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <mutex>

namespace uav_sim {
namespace {

constexpr int kMaxContactsPerPair = 4;
// Soft contact: stiffness ERP/(h*CFM) ~ 8e5 N/m at 400 Hz, damped; keeps ODE stable in a crash.
constexpr double kContactErp = 0.2;
constexpr double kContactCfm = 1e-4;
constexpr double kContactFriction = 0.3;
constexpr uint64_t kMoverPhaseSalt = 0x5048415345000000ULL;

}  // namespace

void ensureOdeInitialised() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
  thread_local bool allocated = false;
  if (!allocated) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    allocated = true;
  }
}

World::World(const WorldParams& params, const Layout& layout, uint64_t mover_seed)
    : params_(params), layout_(layout) {
  ensureOdeInitialised();
  world_ = dWorldCreate();
  dWorldSetGravity(world_, 0.0, 0.0, -9.81);
  dWorldSetAutoDisableFlag(world_, 0);
  space_ = dSimpleSpaceCreate(nullptr);
  contacts_ = dJointGroupCreate(0);

  const double height = params.height_m;
  floor_ = dCreatePlane(space_, 0.0, 0.0, 1.0, 0.0);
  for (const double side : {-1.0, 1.0}) {
    dGeomID wall = dCreateBox(space_, params.length_m, kWallThickness_m, height);
    dGeomSetPosition(wall, 0.5 * params.length_m, side * (0.5 * params.width_m + 0.5 * kWallThickness_m),
                     0.5 * height);
    static_geoms_.push_back(wall);
  }
  for (const Obstacle& o : layout.obstacles) {
    dGeomID g = nullptr;
    if (o.shape == ObstacleShape::kBox) {
      g = dCreateBox(space_, 2.0 * o.half_extents_m.x(), 2.0 * o.half_extents_m.y(), height);
      dMatrix3 r;
      dRFromAxisAndAngle(r, 0.0, 0.0, 1.0, o.yaw_rad);
      dGeomSetRotation(g, r);
    } else {
      g = dCreateCylinder(space_, o.radius_m, height);  // ODE cylinders lie along local z
    }
    dGeomSetPosition(g, o.center_m.x(), o.center_m.y(), 0.5 * height);
    static_geoms_.push_back(g);
  }
  std::mt19937_64 rng(mixSeed(mover_seed ^ kMoverPhaseSalt));
  for (size_t i = 0; i < layout.movers.size(); ++i) {
    const MovingObstacle& m = layout.movers[i];
    Mover mv;
    mv.geom = dCreateCylinder(space_, m.radius_m, height);
    dGeomSetData(mv.geom, reinterpret_cast<void*>(static_cast<intptr_t>(i + 1)));  // 0: not a mover
    mv.y_m = uniform(rng, m.y_min_m, m.y_max_m);
    mv.vy_mps = (uniform01(rng) < 0.5 ? -1.0 : 1.0) * params.moving_obstacle_speed_mps;
    dGeomSetPosition(mv.geom, m.x_m, mv.y_m, 0.5 * height);
    movers_.push_back(mv);
  }
}

World::~World() {
  dJointGroupDestroy(contacts_);
  dSpaceDestroy(space_);  // destroys its geoms
  dWorldDestroy(world_);  // destroys the bodies
}

void World::nearCallback(void* data, dGeomID o1, dGeomID o2) {
  World* self = static_cast<World*>(data);
  const bool first_is_vehicle = dGeomGetBody(o1) == self->collide_body_;
  dGeomID vehicle = first_is_vehicle ? o1 : o2;
  dGeomID other = first_is_vehicle ? o2 : o1;
  dContact contact[kMaxContactsPerPair];
  // g1 = vehicle: each normal points from `other` towards the vehicle.
  const int n = dCollide(vehicle, other, kMaxContactsPerPair, &contact[0].geom, sizeof(dContact));
  if (n <= 0) return;
  if (other == self->floor_) {
    self->collide_summary_.floor = true;
  } else {
    self->collide_summary_.obstacle = true;
  }
  const intptr_t mover = reinterpret_cast<intptr_t>(dGeomGetData(other));
  const Eigen::Vector3d v_other =
      mover > 0 ? Eigen::Vector3d(0.0, self->movers_[static_cast<size_t>(mover - 1)].vy_mps, 0.0)
                : Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    dSurfaceParameters& surface = contact[i].surface;
    surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
    surface.mu = kContactFriction;
    surface.soft_erp = kContactErp;
    surface.soft_cfm = kContactCfm;
    if (mover > 0) {
      // A mover is a geom moved by us, not a body: its velocity enters the contact as surface
      // motion, so the solver sees the same relative velocity as against a kinematic body
      // (row targets: (v_vehicle - v_mover) . n >= pushout, zero relative slip along fdir1).
      const Eigen::Vector3d normal(contact[i].geom.normal[0], contact[i].geom.normal[1], contact[i].geom.normal[2]);
      surface.mode |= dContactMotionN;
      surface.motionN = v_other.dot(normal);
      const Eigen::Vector3d tangential = v_other - surface.motionN * normal;
      if (tangential.norm() > 1e-9) {
        const Eigen::Vector3d t1 = tangential.normalized();
        surface.mode |= dContactFDir1 | dContactMotion1;
        contact[i].fdir1[0] = t1.x();
        contact[i].fdir1[1] = t1.y();
        contact[i].fdir1[2] = t1.z();
        surface.motion1 = tangential.norm();
      }
    }
    dJointID j = dJointCreateContact(self->world_, self->contacts_, &contact[i]);
    dJointAttach(j, self->collide_body_, nullptr);  // the world is static or moved by us
  }
}

ContactSummary World::collide(dGeomID vehicle, dBodyID vehicle_body) {
  dJointGroupEmpty(contacts_);
  collide_body_ = vehicle_body;
  collide_summary_ = ContactSummary{};
  dSpaceCollide2(vehicle, reinterpret_cast<dGeomID>(space_), this, &World::nearCallback);
  return collide_summary_;
}

void World::advanceMovers(double dt_s) {
  for (size_t i = 0; i < movers_.size(); ++i) {
    Mover& mv = movers_[i];
    const MovingObstacle& m = layout_.movers[i];
    mv.y_m += mv.vy_mps * dt_s;
    if (mv.y_m > m.y_max_m) {
      mv.y_m = 2.0 * m.y_max_m - mv.y_m;
      mv.vy_mps = -std::abs(mv.vy_mps);
    } else if (mv.y_m < m.y_min_m) {
      mv.y_m = 2.0 * m.y_min_m - mv.y_m;
      mv.vy_mps = std::abs(mv.vy_mps);
    }
    dGeomSetPosition(mv.geom, m.x_m, mv.y_m, 0.5 * params_.height_m);
  }
}

Eigen::Vector2d World::moverPosition_m(int i) const {
  return Eigen::Vector2d(layout_.movers[static_cast<size_t>(i)].x_m, movers_[static_cast<size_t>(i)].y_m);
}

}  // namespace uav_sim
