// A planar lidar of any beam layout, cast with ODE ray geoms: the simulator's ODE caster
// (Lidar::castOdeRays, 360 beams) and another sensor's layout (a real vehicle's, e.g. a Hokuyo
// UST-10LX-like 720 beams over 270 deg; Simulator::castScan). Body-fixed at the body origin,
// beam i along rotation * (cos a_i, sin a_i, 0) with a_i = angle_min + i * angle_increment.
#pragma once

#include <Eigen/Core>
#include <ode/ode.h>

#include <vector>

namespace uav_sim {

struct BeamLayout {
  int beams = 360;
  double angle_min_rad = -M_PI;
  double angle_increment_rad = 2.0 * M_PI / 360.0;
};

// `beams` beams spread evenly over fov_rad centred on the x axis, both ends included (a
// LaserScan's angle_min = -fov / 2, angle_max = +fov / 2); a full circle (fov 2 pi) does not
// repeat its first beam. Throws std::invalid_argument unless beams >= 2 and fov in (0, 2 pi].
BeamLayout centredLayout(int beams, double fov_rad);

class RayLidar {
 public:
  // Throws std::invalid_argument unless beams >= 1, the angles are finite, the increment > 0
  // and range_max > 0.
  RayLidar(const BeamLayout& layout, double range_max_m);
  ~RayLidar();
  RayLidar(const RayLidar&) = delete;
  RayLidar& operator=(const RayLidar&) = delete;

  const BeamLayout& layout() const { return layout_; }
  // True ranges, one per beam; +inf where nothing is hit within range_max. Geoms outside
  // world_space (the vehicle's own sphere) are not seen.
  void cast(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
            std::vector<double>& out);

 private:
  static void rayCallback(void* data, dGeomID o1, dGeomID o2);

  BeamLayout layout_;
  std::vector<double> cos_, sin_;
  dSpaceID ray_space_ = nullptr;
  std::vector<dGeomID> rays_;
  std::vector<double>* out_ = nullptr;  // scratch for rayCallback
};

}  // namespace uav_sim
