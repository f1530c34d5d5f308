// ODE corridor world: geoms for floor, walls, static obstacles and kinematic movers, and the
// vehicle-vs-world contact generation with soft contacts.
#include "uav_sim/world.hpp"

#include "random.hpp"

#include <mutex>

namespace uav_sim {
namespace {

constexpr double kWallThickness_m = 0.2;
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
  for (const MovingObstacle& m : layout.movers) {
    Mover mv;
    mv.body = dBodyCreate(world_);
    dBodySetKinematic(mv.body);
    mv.geom = dCreateCylinder(space_, m.radius_m, height);
    dGeomSetBody(mv.geom, mv.body);
    mv.y_m = uniform(rng, m.y_min_m, m.y_max_m);
    mv.vy_mps = (uniform01(rng) < 0.5 ? -1.0 : 1.0) * params.moving_obstacle_speed_mps;
    dBodySetPosition(mv.body, m.x_m, mv.y_m, 0.5 * height);
    dBodySetLinearVel(mv.body, 0.0, mv.vy_mps, 0.0);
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
  dContact contact[kMaxContactsPerPair];
  const int n = dCollide(o1, o2, kMaxContactsPerPair, &contact[0].geom, sizeof(dContact));
  if (n <= 0) return;
  // o1 is the vehicle geom (dSpaceCollide2 keeps argument order for a geom vs a space).
  dGeomID other = (dGeomGetBody(o1) == self->collide_body_) ? o2 : o1;
  self->collide_summary_.any = true;
  if (other == self->floor_) self->collide_summary_.floor = true;
  dBodyID other_body = dGeomGetBody(other);
  for (int i = 0; i < n; ++i) {
    contact[i].surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
    contact[i].surface.mu = kContactFriction;
    contact[i].surface.soft_erp = kContactErp;
    contact[i].surface.soft_cfm = kContactCfm;
    dJointID j = dJointCreateContact(self->world_, self->contacts_, &contact[i]);
    dJointAttach(j, self->collide_body_, other_body);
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
    dBodySetPosition(mv.body, m.x_m, mv.y_m, 0.5 * params_.height_m);
    dBodySetLinearVel(mv.body, 0.0, mv.vy_mps, 0.0);
  }
}

Eigen::Vector2d World::moverPosition_m(int i) const {
  return Eigen::Vector2d(layout_.movers[static_cast<size_t>(i)].x_m, movers_[static_cast<size_t>(i)].y_m);
}

}  // namespace uav_sim
