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

// Like ODE's ray colliders, a ray starting inside a solid reports where it leaves it.
double rayBox(const LocalPrimitive& p, const Eigen::Vector3d& d, double t_max) {
  double lo = -kInf, hi = kInf;
  for (int k = 0; k < 3; ++k) {
    const double o = p.origin[k], h = p.half[k];
    if (std::abs(d[k]) < kParallelEps) {
      if (o < -h || o > h) return kInf;
      continue;
    }
    const double inv = 1.0 / d[k];
    double a = (-h - o) * inv, b = (h - o) * inv;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
    if (lo > hi || hi < 0.0 || lo > t_max) return kInf;
  }
  const double t = lo >= 0.0 ? lo : hi;
  return t <= t_max ? t : kInf;
}

double rayCylinder(const LocalPrimitive& p, const Eigen::Vector3d& d, double t_max) {
  const double r = p.half.x(), hl = p.half.z();
  const Eigen::Vector3d& o = p.origin;
  double best = kInf;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > kParallelEps) {
    const double b = o.x() * d.x() + o.y() * d.y();
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double q = std::sqrt(disc);
      for (const double t : {(-b - q) / a, (-b + q) / a}) {
        if (t >= 0.0 && t < best && std::abs(o.z() + t * d.z()) <= hl) best = t;
      }
    }
  }
  if (std::abs(d.z()) > kParallelEps) {
    for (const double zc : {-hl, hl}) {
      const double t = (zc - o.z()) / d.z();
      if (t < 0.0 || t >= best) continue;
      const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
      if (x * x + y * y <= r * r) best = t;
    }
  }
  return best <= t_max ? best : kInf;
}

}  // namespace

Lidar::Lidar(const LidarParams& params) : params_(params), rays_(BeamLayout{}, params.range_max_m) {
  for (int i = 0; i < kNumBeams; ++i) {
    const double a = -M_PI + i * (2.0 * M_PI / kNumBeams);
    cos_[i] = std::cos(a);
    sin_[i] = std::sin(a);
  }
}

void Lidar::castAnalytic(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
                         BeamRanges& out) const {
  const double range = params_.range_max_m;
  const double step = 2.0 * M_PI / kNumBeams;
  const Eigen::Vector3d bx = rotation.col(0), by = rotation.col(1), bz = rotation.col(2);
  std::array<double, kNumBeams> best;
  std::array<char, kNumBeams> hit;
  best.fill(range);
  hit.fill(0);

  auto castBeams = [&](const LocalPrimitive& p, int first, int count) {
    for (int j = 0; j < count; ++j) {
      const int i = (first + j) % kNumBeams;
      const double c = cos_[i], s = sin_[i];
      double t;
      if (p.cls == dPlaneClass) {
        const double k = c * p.u.x() + s * p.u.y();
        t = k == 0.0 ? kInf : -p.plane_offset / k;
        if (t < 0.0) t = kInf;
      } else {
        const Eigen::Vector3d d = c * p.u + s * p.v;
        t = p.cls == dBoxClass ? rayBox(p, d, best[i]) : rayCylinder(p, d, best[i]);
      }
      if (t <= best[i]) {
        best[i] = t;
        hit[i] = 1;
      }
    }
  };

  const int count = dSpaceGetNumGeoms(world_space);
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
      // |n . beam| <= |u|, and a hit within range needs |n . beam| >= |offset| / range.
      if (std::hypot(p.u.x(), p.u.y()) * range < std::abs(p.plane_offset)) continue;
      castBeams(p, 0, kNumBeams);
      continue;
    }
    if (p.cls != dBoxClass && p.cls != dCylinderClass) continue;  // the corridor has no other kinds

    // Beam sector: the geom lies inside the vertical cylinder around its AABB footprint, whose
    // cut with the beam plane lies inside a circle of radius r_xy / cos(tilt) around the point
    // where the cylinder's axis meets the plane.
    dReal aabb[6];
    dGeomGetAABB(g, aabb);
    const double cx = 0.5 * (aabb[0] + aabb[1]), cy = 0.5 * (aabb[2] + aabb[3]);
    const double r_xy = 0.5 * std::hypot(aabb[1] - aabb[0], aabb[3] - aabb[2]);
    int first = 0, n_beams = kNumBeams;
    if (bz.z() > 0.2) {
      const double z = origin_m.z() - (bz.x() * (cx - origin_m.x()) + bz.y() * (cy - origin_m.y())) / bz.z();
      const Eigen::Vector3d q(cx - origin_m.x(), cy - origin_m.y(), z - origin_m.z());
      const double px = q.dot(bx), py = q.dot(by);
      const double rho = std::hypot(px, py), radius = r_xy / bz.z();
      if (rho - radius > range) continue;
      if (rho > radius) {
        const double half = std::asin(radius / rho);
        const double centre = std::atan2(py, px);
        const int lo = static_cast<int>(std::floor((centre - half + M_PI) / step)) - 1;
        const int hi = static_cast<int>(std::ceil((centre + half + M_PI) / step)) + 1;
        first = ((lo % kNumBeams) + kNumBeams) % kNumBeams;
        n_beams = std::min(kNumBeams, hi - lo + 1);
      }
    }
    const dReal* pos = dGeomGetPosition(g);
    const Eigen::Matrix3d rb = odeRotation(g);
    const Eigen::Matrix3d rt = rb.transpose();
    if (p.cls == dBoxClass && n_beams == kNumBeams && bz.z() > 0.2 && rb(2, 2) == 1.0) {
      // An upright box (a long wall): its cut with the beam plane is the quadrilateral where its
      // four vertical edges meet the plane; only beams within that polygon's angular span can hit.
      dVector3 len;
      dGeomBoxGetLengths(g, len);
      const Eigen::Vector2d ex = 0.5 * len[0] * rb.col(0).head<2>(), ey = 0.5 * len[1] * rb.col(1).head<2>();
      const Eigen::Vector2d centre(pos[0], pos[1]);
      const Eigen::Vector2d corners[4] = {centre + ex + ey, centre - ex + ey, centre - ex - ey, centre + ex - ey};
      Eigen::Vector2d poly[4];
      for (int j = 0; j < 4; ++j) {
        const double z = origin_m.z() - (bz.x() * (corners[j].x() - origin_m.x()) +
                                         bz.y() * (corners[j].y() - origin_m.y())) / bz.z();
        const Eigen::Vector3d q(corners[j].x() - origin_m.x(), corners[j].y() - origin_m.y(), z - origin_m.z());
        poly[j] = Eigen::Vector2d(q.dot(bx), q.dot(by));
      }
      int sign = 0;
      bool inside = true;
      for (int j = 0; j < 4 && inside; ++j) {
        const Eigen::Vector2d e = poly[(j + 1) % 4] - poly[j];
        const double cross = e.x() * -poly[j].y() - e.y() * -poly[j].x();
        const int sj = cross > 0.0 ? 1 : -1;
        inside = sign == 0 || sj == sign;
        sign = sj;
      }
      if (!inside) {
        const double a0 = std::atan2(poly[0].y(), poly[0].x());
        double dmin = 0.0, dmax = 0.0;
        for (int j = 1; j < 4; ++j) {
          const double dj = std::remainder(std::atan2(poly[j].y(), poly[j].x()) - a0, 2.0 * M_PI);
          dmin = std::min(dmin, dj);
          dmax = std::max(dmax, dj);
        }
        const int lo = static_cast<int>(std::floor((a0 + dmin + M_PI) / step)) - 1;
        const int hi = static_cast<int>(std::ceil((a0 + dmax + M_PI) / step)) + 1;
        first = ((lo % kNumBeams) + kNumBeams) % kNumBeams;
        n_beams = std::min(kNumBeams, hi - lo + 1);
      }
    }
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
    castBeams(p, first, n_beams);
  }
  for (int i = 0; i < kNumBeams; ++i) out[i] = hit[i] ? best[i] : kInf;
}

void Lidar::castOdeRays(dSpaceID world_space, const Eigen::Vector3d& origin_m, const Eigen::Matrix3d& rotation,
                        BeamRanges& out) {
  rays_.cast(world_space, origin_m, rotation, ray_ranges_);
  std::copy(ray_ranges_.begin(), ray_ranges_.end(), out.begin());
}

float finishRange(double true_range_m, double noise_m, const LidarParams& params) {
  const double r = true_range_m + noise_m;
  if (!std::isfinite(true_range_m) || r > params.range_max_m) return std::numeric_limits<float>::infinity();
  if (r < params.range_min_m) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(r);
}

void Lidar::finishScan(const BeamRanges& true_ranges, std::mt19937_64& rng, double stamp_s, LidarScan& scan) const {
  const Ziggurat& gauss = Ziggurat::instance();
  scan.range_min_m = params_.range_min_m;
  scan.range_max_m = params_.range_max_m;
  scan.stamp_s = stamp_s;
  for (int i = 0; i < kNumBeams; ++i) {
    const double noise = params_.noise_sd_m * gauss(rng);  // drawn for every beam
    scan.ranges_m[i] = finishRange(true_ranges[i], noise, params_);
  }
}

}  // namespace uav_sim
