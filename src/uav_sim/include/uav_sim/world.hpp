// The ODE world of one episode: gravity, the corridor (floor plane, two side walls, open roof
// and open ends), the layout's static obstacles and its moving obstacles. The vehicle's geom is
// kept outside space() so that lidar rays cast against space() never see the vehicle itself.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/layout.hpp"

#include <ode/ode.h>

#include <cstdint>
#include <vector>

namespace uav_sim {

// The side walls: boxes this thick, just outside y = +-width_m / 2, over the corridor's length
// and height.
constexpr double kWallThickness_m = 0.2;

// Process-wide ODE set-up (dInitODE2 once, per-thread collision data); idempotent.
void ensureOdeInitialised();

// What the vehicle touched in one collide(). The floor is kept apart: touching it is a crash,
// not a collision event (DESIGN 4.4 v3).
struct ContactSummary {
  bool obstacle = false;  // a static or moving obstacle or a side wall
  bool floor = false;
};

class World {
 public:
  // mover_seed sets the movers' initial y and direction; everything else comes from layout.
  World(const WorldParams& params, const Layout& layout, uint64_t mover_seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  dWorldID odeWorld() const { return world_; }
  dSpaceID space() const { return space_; }
  const Layout& layout() const { return layout_; }

  // Collides `vehicle` against the world and turns every contact into a soft contact joint with
  // `vehicle_body`; the joints live until the next collide().
  ContactSummary collide(dGeomID vehicle, dBodyID vehicle_body);
  // Advances the movers' kinematics by dt_s (call once per physics substep, after dWorldStep).
  void advanceMovers(double dt_s);
  // Current centre of mover i in the floor plane.
  Eigen::Vector2d moverPosition_m(int i) const;

 private:
  // Movers are body-less geoms placed by advanceMovers(): ODE kinematic bodies cost more than
  // the rest of the physics (islands, integration); the contact gets their velocity instead.
  struct Mover {
    dGeomID geom = nullptr;
    double y_m = 0.0;
    double vy_mps = 0.0;
  };
  static void nearCallback(void* data, dGeomID o1, dGeomID o2);

  WorldParams params_;
  Layout layout_;
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  dGeomID floor_ = nullptr;
  std::vector<dGeomID> static_geoms_;
  std::vector<Mover> movers_;
  // Scratch state of one collide() call.
  dBodyID collide_body_ = nullptr;
  ContactSummary collide_summary_;
};

}  // namespace uav_sim
