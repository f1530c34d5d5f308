#include "uav_sim/ray_lidar.hpp"

#include "uav_sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace uav_sim {

BeamLayout centredLayout(int beams, double fov_rad) {
  if (beams < 2 || !(fov_rad > 0.0 && fov_rad <= 2.0 * M_PI)) {
    throw std::invalid_argument("lidar layout: need >= 2 beams and a field of view in (0, 2 pi], got " +
                                std::to_string(beams) + " beams over " + std::to_string(fov_rad) + " rad");
  }
  const bool circle = fov_rad >= 2.0 * M_PI;
  BeamLayout l;
  l.beams = beams;
  l.angle_increment_rad = fov_rad / (circle ? beams : beams - 1);
  l.angle_min_rad = circle ? -M_PI : -0.5 * fov_rad;
  return l;
}

RayLidar::RayLidar(const BeamLayout& layout, double range_max_m) : layout_(layout) {
  if (layout.beams < 1 || !std::isfinite(layout.angle_min_rad) || !std::isfinite(layout.angle_increment_rad) ||
      !(layout.angle_increment_rad > 0.0) || !(range_max_m > 0.0)) {
    throw std::invalid_argument("RayLidar: need >= 1 beam, finite angles, an increment > 0 and range_max > 0");
  }
  ensureOdeInitialised();
  cos_.resize(static_cast<size_t>(layout.beams));
  sin_.resize(static_cast<size_t>(layout.beams));
  rays_.resize(static_cast<size_t>(layout.beams));
  ray_space_ = dSimpleSpaceCreate(nullptr);
  for (int i = 0; i < layout.beams; ++i) {
    const double a = layout.angle_min_rad + i * layout.angle_increment_rad;
    cos_[i] = std::cos(a);
    sin_[i] = std::sin(a);
    rays_[i] = dCreateRay(ray_space_, range_max_m);
    dGeomSetData(rays_[i], reinterpret_cast<void*>(static_cast<intptr_t>(i)));
  }
}

RayLidar::~RayLidar() { dSpaceDestroy(ray_space_); }

void RayLidar::cast(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
                    std::vector<double>& out) {
  out.assign(static_cast<size_t>(layout_.beams), std::numeric_limits<double>::infinity());
  for (int i = 0; i < layout_.beams; ++i) {
    const Eigen::Vector3d d = cos_[i] * rotation.col(0) + sin_[i] * rotation.col(1);
    dGeomRaySet(rays_[i], origin_m.x(), origin_m.y(), origin_m.z(), d.x(), d.y(), d.z());
  }
  out_ = &out;
  dSpaceCollide2(reinterpret_cast<dGeomID>(ray_space_), reinterpret_cast<dGeomID>(world_space), this,
                 &RayLidar::rayCallback);
  out_ = nullptr;
}

void RayLidar::rayCallback(void* data, dGeomID o1, dGeomID o2) {
  RayLidar* self = static_cast<RayLidar*>(data);
  dGeomID ray = o1, other = o2;
  if (dGeomGetClass(ray) != dRayClass) std::swap(ray, other);
  dContactGeom contact;
  if (dCollide(ray, other, 1, &contact, sizeof(dContactGeom)) > 0) {
    const auto i = static_cast<size_t>(reinterpret_cast<intptr_t>(dGeomGetData(ray)));
    (*self->out_)[i] = std::min((*self->out_)[i], static_cast<double>(contact.depth));
  }
}

}  // namespace uav_sim
