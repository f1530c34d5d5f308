// Lidar casters. The analytic caster reads every geom of the world space from ODE (class, pose,
// size) at each scan, culls those whose AABB is beyond range, and intersects the beams exactly.
#include "uav_sim/lidar.hpp"

#include "random.hpp"
#include "uav_sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace uav_sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kParallelEps = 1e-12;

// A primitive in the frame where it is axis-aligned, with the beam basis pre-rotated into it:
// beam direction (local) = cos(a) * u + sin(a) * v.
struct LocalPrimitive {
  int cls = -1;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // ray origin in the primitive frame
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();    // box half extents; cylinder (r, r, half length)
  double plane_offset = 0.0;  // plane: n . origin - d (signed distance of the origin)
};

Eigen::Matrix3d odeRotation(dGeomID g) {
  const dReal* r = dGeomGetRotation(g);  // 3x4 row-major
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10];
  return m;
}

double rayBox(const LocalPrimitive& p, const Eigen::Vector3d& d, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    const double o = p.origin[k], h = p.half[k];
    if (std::abs(d[k]) < kParallelEps) {
      if (o < -h || o > h) return kInf;
      continue;
    }
    const double inv = 1.0 / d[k];
    double a = (-h - o) * inv, b = (h - o) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return kInf;
  }
  return t0;
}

double rayCylinder(const LocalPrimitive& p, const Eigen::Vector3d& d, double t_max) {
  const double r = p.half.x(), hl = p.half.z();
  const Eigen::Vector3d& o = p.origin;
  double best = kInf;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double c = o.x() * o.x() + o.y() * o.y() - r * r;
  if (c <= 0.0 && std::abs(o.z()) <= hl) return 0.0;  // origin inside
  if (a > kParallelEps) {
    const double b = o.x() * d.x() + o.y() * d.y();
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / a;  // entering the infinite side surface
      if (t >= 0.0 && t <= t_max && std::abs(o.z() + t * d.z()) <= hl) best = t;
    }
  }
  if (std::abs(d.z()) > kParallelEps) {
    for (const double zc : {-hl, hl}) {
      const double t = (zc - o.z()) / d.z();
      if (t < 0.0 || t > t_max || t >= best) continue;
      const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
      if (x * x + y * y <= r * r) best = t;
    }
  }
  return best;
}

}  // namespace

Lidar::Lidar(const LidarParams& params) : params_(params) {
  ensureOdeInitialised();
  for (int i = 0; i < kNumBeams; ++i) {
    const double a = -M_PI + i * (2.0 * M_PI / kNumBeams);
    cos_[i] = std::cos(a);
    sin_[i] = std::sin(a);
  }
  ray_space_ = dSimpleSpaceCreate(nullptr);
  for (int i = 0; i < kNumBeams; ++i) {
    rays_[i] = dCreateRay(ray_space_, params_.range_max_m);
    dGeomSetData(rays_[i], reinterpret_cast<void*>(static_cast<intptr_t>(i)));
  }
}

Lidar::~Lidar() { dSpaceDestroy(ray_space_); }

void Lidar::castAnalytic(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
                         BeamRanges& out) const {
  const double range = params_.range_max_m;
  const Eigen::Vector3d bx = rotation.col(0), by = rotation.col(1);
  LocalPrimitive prims[64];
  int n = 0;
  const int count = dSpaceGetNumGeoms(world_space);
  std::vector<LocalPrimitive> overflow;
  for (int gi = 0; gi < count; ++gi) {
    dGeomID g = dSpaceGetGeom(world_space, gi);
    LocalPrimitive p;
    p.cls = dGeomGetClass(g);
    if (p.cls == dPlaneClass) {
      dVector4 pl;
      dGeomPlaneGetParams(g, pl);
      const Eigen::Vector3d nrm(pl[0], pl[1], pl[2]);
      p.plane_offset = nrm.dot(origin_m) - pl[3];
      if (std::abs(p.plane_offset) > range) continue;
      p.u = Eigen::Vector3d(nrm.dot(bx), nrm.dot(by), 0.0);  // n . beam = cos*u.x + sin*u.y
    } else if (p.cls == dBoxClass || p.cls == dCylinderClass) {
      dReal aabb[6];
      dGeomGetAABB(g, aabb);
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double lo = aabb[2 * k] - origin_m[k], hi = origin_m[k] - aabb[2 * k + 1];
        const double e = std::max({lo, hi, 0.0});
        d2 += e * e;
      }
      if (d2 > range * range) continue;
      const dReal* pos = dGeomGetPosition(g);
      const Eigen::Matrix3d rt = odeRotation(g).transpose();
      p.origin = rt * (origin_m - Eigen::Vector3d(pos[0], pos[1], pos[2]));
      p.u = rt * bx;
      p.v = rt * by;
      if (p.cls == dBoxClass) {
        dVector3 len;
        dGeomBoxGetLengths(g, len);
        p.half = Eigen::Vector3d(0.5 * len[0], 0.5 * len[1], 0.5 * len[2]);
      } else {
        dReal radius, length;
        dGeomCylinderGetParams(g, &radius, &length);
        p.half = Eigen::Vector3d(radius, radius, 0.5 * length);
      }
    } else {
      continue;  // the corridor holds only planes, boxes and cylinders
    }
    if (n < 64) {
      prims[n++] = p;
    } else {
      overflow.push_back(p);
    }
  }
  auto castOne = [&](const LocalPrimitive& p, double c, double s, double best) {
    if (p.cls == dPlaneClass) {
      const double k = c * p.u.x() + s * p.u.y();
      if (k == 0.0) return kInf;
      const double t = -p.plane_offset / k;
      return (t >= 0.0 && t <= best) ? t : kInf;
    }
    const Eigen::Vector3d d = c * p.u + s * p.v;
    return p.cls == dBoxClass ? rayBox(p, d, best) : rayCylinder(p, d, best);
  };
  for (int i = 0; i < kNumBeams; ++i) {
    const double c = cos_[i], s = sin_[i];
    double best = range;
    bool hit = false;
    for (int k = 0; k < n; ++k) {
      const double t = castOne(prims[k], c, s, best);
      if (t <= best) {
        best = t;
        hit = true;
      }
    }
    for (const LocalPrimitive& p : overflow) {
      const double t = castOne(p, c, s, best);
      if (t <= best) {
        best = t;
        hit = true;
      }
    }
    out[i] = hit ? best : kInf;
  }
}

void Lidar::rayCallback(void* data, dGeomID o1, dGeomID o2) {
  Lidar* self = static_cast<Lidar*>(data);
  dGeomID ray = o1, other = o2;
  if (dGeomGetClass(ray) != dRayClass) std::swap(ray, other);
  dContactGeom contact;
  if (dCollide(ray, other, 1, &contact, sizeof(dContactGeom)) > 0) {
    const int i = static_cast<int>(reinterpret_cast<intptr_t>(dGeomGetData(ray)));
    (*self->ode_out_)[i] = std::min((*self->ode_out_)[i], static_cast<double>(contact.depth));
  }
}

void Lidar::castOdeRays(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
                        BeamRanges& out) {
  for (int i = 0; i < kNumBeams; ++i) {
    const Eigen::Vector3d d = cos_[i] * rotation.col(0) + sin_[i] * rotation.col(1);
    dGeomRaySet(rays_[i], origin_m.x(), origin_m.y(), origin_m.z(), d.x(), d.y(), d.z());
    out[i] = kInf;
  }
  ode_out_ = &out;
  dSpaceCollide2(reinterpret_cast<dGeomID>(ray_space_), reinterpret_cast<dGeomID>(world_space), this,
                 &Lidar::rayCallback);
  ode_out_ = nullptr;
}

void Lidar::finishScan(const BeamRanges& true_ranges, std::mt19937_64& rng, double stamp_s, LidarScan& scan) const {
  GaussianSource gauss;
  scan.range_min_m = params_.range_min_m;
  scan.range_max_m = params_.range_max_m;
  scan.stamp_s = stamp_s;
  for (int i = 0; i < kNumBeams; ++i) {
    const double noise = params_.noise_sd_m * gauss.next(rng);  // drawn for every beam: fixed stream use
    const double r = true_ranges[i] + noise;
    if (!std::isfinite(true_ranges[i]) || r > params_.range_max_m) {
      scan.ranges_m[i] = std::numeric_limits<float>::infinity();
    } else if (r < params_.range_min_m) {
      scan.ranges_m[i] = -std::numeric_limits<float>::infinity();
    } else {
      scan.ranges_m[i] = static_cast<float>(r);
    }
  }
}

}  // namespace uav_sim
