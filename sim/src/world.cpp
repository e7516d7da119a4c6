// World: turns a generator's WorldDescription into an Embree scene and answers ray and terrain queries.
#include "legslam/sim/world.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

#include "legslam/core/error.hpp"
#include "world_scene.hpp"

namespace legslam::sim {

const char* materialName(Material m) {
  switch (m) {
    case Material::kNone: return "none";
    case Material::kGround: return "ground";
    case Material::kBuilding: return "building";
    case Material::kFoliage: return "foliage";
    case Material::kTrunk: return "trunk";
    case Material::kObject: return "object";
    case Material::kPedestrian: return "pedestrian";
  }
  return "unknown";
}

namespace {
struct PedestrianGeometry;
}  // namespace

struct World::Impl {
  WorldConfig config;
  WorldDescription desc;
  double loop_length = 0.0;
  size_t triangle_count = 0;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Material> geom_material;  ///< indexed by Embree geomID
  std::shared_ptr<PedestrianGeometry> pedestrians;  ///< user data of the pedestrian geometry

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Eigen::Vector2d Pedestrian::positionAt(double t) const {
  const bool polyline = path.size() >= 2;
  const double len = polyline ? polylineLength(path) : (b - a).norm();
  const Eigen::Vector2d start = polyline ? path.front() : a;
  if (len < 1e-9 || speed <= 0.0) return start;
  // Ping-pong along the segment: distance travelled folded into [0, len].
  double s = std::fmod(speed * (t + phase), 2.0 * len);
  if (s < 0) s += 2.0 * len;
  if (s > len) s = 2.0 * len - s;
  if (!polyline) return a + (b - a) * (s / len);
  for (size_t i = 1; i < path.size(); ++i) {
    const double seg = (path[i] - path[i - 1]).norm();
    if (s <= seg || i + 1 == path.size()) return path[i - 1] + (path[i] - path[i - 1]) * (seg > 0 ? std::min(1.0, s / seg) : 0.0);
    s -= seg;
  }
  return path.back();
}

Eigen::Vector4d Pedestrian::extent() const {
  Eigen::Vector2d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  if (path.size() >= 2) {
    lo = hi = path.front();
    for (const Eigen::Vector2d& p : path) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  return {lo.x(), lo.y(), hi.x(), hi.y()};
}

namespace {

/// Intersection context carrying the query time to the pedestrian geometry (Embree passes the context through).
struct TimedContext {
  RTCIntersectContext embree;  // must stay first
  double t;
};

struct PedestrianGeometry {
  const std::vector<Pedestrian>* pedestrians;
  const Terrain* terrain;
  Eigen::Vector4d ground_bounds;  ///< where the operator may walk
  bool has_operator = false;  ///< the last primitive is the operator
  /// The operator's position at time t; set by World::setOperatorPath before the first cast.
  std::function<Eigen::Vector2d(double)> operator_path;
  Pedestrian operator_body{};  ///< its size (radius, height)
  const Pedestrian& body(unsigned i) const { return i < pedestrians->size() ? (*pedestrians)[i] : operator_body; }
};

void pedestrianBounds(const RTCBoundsFunctionArguments* args) {
  const auto* geo = static_cast<const PedestrianGeometry*>(args->geometryUserPtr);
  const Pedestrian& p = geo->body(args->primID);
  RTCBounds* b = args->bounds_o;
  if (args->primID >= geo->pedestrians->size()) {  // the operator may be anywhere on the ground
    const Eigen::Vector4d& g = geo->ground_bounds;
    b->lower_x = static_cast<float>(g[0]), b->lower_y = static_cast<float>(g[1]), b->lower_z = -1e4f;
    b->upper_x = static_cast<float>(g[2]), b->upper_y = static_cast<float>(g[3]), b->upper_z = 1e4f;
    return;
  }
  const Eigen::Vector4d e = p.extent();
  double zlo = 1e300, zhi = -1e300;
  const int nx = std::max(2, static_cast<int>((e[2] - e[0]) / 0.5) + 1);
  const int ny = std::max(2, static_cast<int>((e[3] - e[1]) / 0.5) + 1);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const double x = e[0] + (e[2] - e[0]) * i / (nx - 1), y = e[1] + (e[3] - e[1]) * j / (ny - 1);
      const double h = geo->terrain->height(x, y);
      zlo = std::min(zlo, h);
      zhi = std::max(zhi, h);
    }
  }
  b->lower_x = static_cast<float>(e[0] - p.radius - 0.05);
  b->lower_y = static_cast<float>(e[1] - p.radius - 0.05);
  b->lower_z = static_cast<float>(zlo - 0.5);
  b->upper_x = static_cast<float>(e[2] + p.radius + 0.05);
  b->upper_y = static_cast<float>(e[3] + p.radius + 0.05);
  b->upper_z = static_cast<float>(zhi + p.height + 0.1);
}

// Vertical cylinder standing on the terrain (its foot buried 0.3 m so slopes leave no gap), with a top cap.
void pedestrianIntersect(const RTCIntersectFunctionNArguments* args) {
  const auto* geo = static_cast<const PedestrianGeometry*>(args->geometryUserPtr);
  const Pedestrian& p = geo->body(args->primID);
  const double t = reinterpret_cast<const TimedContext*>(args->context)->t;
  const bool is_operator = args->primID >= geo->pedestrians->size();
  if (is_operator && !geo->operator_path) return;  // not placed yet
  const Eigen::Vector2d c = is_operator ? geo->operator_path(t) : p.positionAt(t);
  const double ground = geo->terrain->height(c.x(), c.y());
  const double z0 = ground - 0.3, z1 = ground + p.height;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const double ox = RTCRayN_org_x(ray, args->N, i) - c.x(), oy = RTCRayN_org_y(ray, args->N, i) - c.y();
    const double oz = RTCRayN_org_z(ray, args->N, i);
    const double dx = RTCRayN_dir_x(ray, args->N, i), dy = RTCRayN_dir_y(ray, args->N, i);
    const double dz = RTCRayN_dir_z(ray, args->N, i);
    const double tnear = RTCRayN_tnear(ray, args->N, i);
    double best = RTCRayN_tfar(ray, args->N, i);
    Eigen::Vector3d normal;
    bool found = false;
    const double a = dx * dx + dy * dy;
    if (a > 1e-12) {
      const double b = ox * dx + oy * dy, cc = ox * ox + oy * oy - p.radius * p.radius;
      const double disc = b * b - a * cc;
      if (disc >= 0 && cc > 0) {  // origin outside the cylinder
        const double s = (-b - std::sqrt(disc)) / a;
        const double z = oz + s * dz;
        if (s > tnear && s < best && z >= z0 && z <= z1) {
          best = s;
          normal = Eigen::Vector3d(ox + s * dx, oy + s * dy, 0.0) / p.radius;
          found = true;
        }
      }
    }
    if (std::abs(dz) > 1e-12) {
      const double s = (z1 - oz) / dz;
      const double x = ox + s * dx, y = oy + s * dy;
      if (s > tnear && s < best && x * x + y * y <= p.radius * p.radius) {
        best = s;
        normal = Eigen::Vector3d::UnitZ();
        found = true;
      }
    }
    if (!found) continue;
    RTCRayN_tfar(ray, args->N, i) = static_cast<float>(best);
    RTCHitN_Ng_x(hit, args->N, i) = static_cast<float>(normal.x());
    RTCHitN_Ng_y(hit, args->N, i) = static_cast<float>(normal.y());
    RTCHitN_Ng_z(hit, args->N, i) = static_cast<float>(normal.z());
    RTCHitN_u(hit, args->N, i) = 0.f;
    RTCHitN_v(hit, args->N, i) = 0.f;
    RTCHitN_primID(hit, args->N, i) = args->primID;
    RTCHitN_geomID(hit, args->N, i) = args->geomID;
    RTCHitN_instID(hit, args->N, i, 0) = args->context->instID[0];
  }
}

void checkDevice(RTCDevice device, const char* what) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw Error(std::string("embree failed while ") + what + " (error code " + std::to_string(err) + ")");
  }
}

}  // namespace

std::unique_ptr<World> World::create(const WorldConfig& config) {
  if (config.name != "factory" && config.name != "cocopark" && config.name != "park" && config.name != "city" &&
      config.name != "flat") {
    throw Error("unknown world '" + config.name + "': expected factory, cocopark, park, city or flat");
  }
  if (!(config.operator_offset_m == 0.0 || (config.operator_offset_m >= 0.5 && config.operator_offset_m <= 5.0))) {
    throw Error("world operator_offset_m = " + std::to_string(config.operator_offset_m) +
                ": expected 0 (no operator) or 0.5 to 5 m");
  }
  if (!(config.length_m == 0.0 || config.length_m >= 50.0) || !std::isfinite(config.length_m)) {
    throw Error("world length_m = " + std::to_string(config.length_m) +
                ": expected 0 (full loop) or at least 50 m");
  }
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->desc = config.name == "factory"    ? buildFactory(config)
               : config.name == "cocopark" ? buildCocopark(config)
               : config.name == "park"     ? buildPark(config)
               : config.name == "city"     ? buildCity(config)
                                           : buildFlat(config);
  impl->desc.has_operator = config.operator_offset_m > 0.0;
  impl->loop_length = polylineLength(impl->desc.loop);

  impl->device = rtcNewDevice(nullptr);
  if (!impl->device) throw Error("embree: could not create a device");
  impl->scene = rtcNewScene(impl->device);
  rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  for (int m = 0; m < kMaterialCount; ++m) {
    TriangleMesh& mesh = impl->desc.meshes[m];
    if (mesh.triangles.empty()) continue;
    RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) std::memcpy(v + 3 * i, mesh.vertices[i].data(), 12);
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) idx[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(impl->scene, geom);
    rtcReleaseGeometry(geom);
    if (impl->geom_material.size() <= id) impl->geom_material.resize(id + 1, Material::kNone);
    impl->geom_material[id] = static_cast<Material>(m);
    impl->triangle_count += mesh.triangles.size();
    mesh = TriangleMesh{};  // Embree holds its own copy
  }
  if (!impl->desc.pedestrians.empty() || impl->desc.has_operator) {
    RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(
        geom, static_cast<unsigned>(impl->desc.pedestrians.size() + (impl->desc.has_operator ? 1 : 0)));
    // The user data lives in the Impl, which releases the scene first (see ~Impl).
    auto user = std::make_shared<PedestrianGeometry>();
    user->pedestrians = &impl->desc.pedestrians;
    user->terrain = &impl->desc.terrain;
    user->ground_bounds = impl->desc.ground_bounds;
    user->has_operator = impl->desc.has_operator;
    user->operator_body.height = 1.8;
    rtcSetGeometryUserData(geom, user.get());
    rtcSetGeometryBoundsFunction(geom, pedestrianBounds, nullptr);
    rtcSetGeometryIntersectFunction(geom, pedestrianIntersect);
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(impl->scene, geom);
    rtcReleaseGeometry(geom);
    if (impl->geom_material.size() <= id) impl->geom_material.resize(id + 1, Material::kNone);
    impl->geom_material[id] = Material::kPedestrian;
    impl->pedestrians = user;
  }
  rtcCommitScene(impl->scene);
  checkDevice(impl->device, "building the scene");
  return std::unique_ptr<World>(new World(std::move(impl)));
}

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::~World() = default;

const std::string& World::name() const { return impl_->config.name; }
const WorldConfig& World::config() const { return impl_->config; }
const std::vector<Eigen::Vector2d>& World::loop() const { return impl_->desc.loop; }
double World::loopLength() const { return impl_->loop_length; }
double World::groundHeight(double x, double y) const { return impl_->desc.terrain.height(x, y); }
Eigen::Vector3d World::groundNormal(double x, double y) const {
  const Eigen::Vector2d g = impl_->desc.terrain.gradient(x, y);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}
Eigen::Vector4d World::groundBounds() const { return impl_->desc.ground_bounds; }
size_t World::triangleCount() const { return impl_->triangle_count; }
size_t World::pedestrianCount() const { return impl_->desc.pedestrians.size(); }
bool World::openCanopies() const { return impl_->desc.open_canopies; }
const std::vector<Eigen::Vector2d>& World::trees() const { return impl_->desc.trees; }

void World::setOperatorPath(std::function<Eigen::Vector2d(double)> position) {
  if (!impl_->desc.has_operator) throw Error("world '" + name() + "' has no operator (operator_offset_m = 0)");
  impl_->pedestrians->operator_path = std::move(position);
}

void World::castRays(const Eigen::Vector3f* origins, const Eigen::Vector3f* dirs, size_t n, float max_range,
                     double t, RayHit* hits) const {
  // Packets of 8 rays (a LiDAR column is two packets): Embree traverses them together, which suits the coherent
  // fans of a spinning sensor.
  constexpr size_t kPacket = 8;
  TimedContext ctx;
  rtcInitIntersectContext(&ctx.embree);
  ctx.embree.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  ctx.t = t;
  for (size_t start = 0; start < n; start += kPacket) {
    const size_t m = std::min(kPacket, n - start);
    alignas(32) RTCRayHit8 rh;
    alignas(32) int valid[kPacket];
    for (size_t i = 0; i < kPacket; ++i) {
      const bool active = i < m;
      valid[i] = active ? -1 : 0;
      const Eigen::Vector3f& o = origins[start + (active ? i : 0)];
      const Eigen::Vector3f& d = dirs[start + (active ? i : 0)];
      rh.ray.org_x[i] = o.x(), rh.ray.org_y[i] = o.y(), rh.ray.org_z[i] = o.z();
      rh.ray.dir_x[i] = d.x(), rh.ray.dir_y[i] = d.y(), rh.ray.dir_z[i] = d.z();
      rh.ray.tnear[i] = 0.f;
      rh.ray.tfar[i] = max_range;
      rh.ray.time[i] = 0.f;
      rh.ray.mask[i] = 0xFFFFFFFFu;
      rh.ray.id[i] = static_cast<unsigned>(i);
      rh.ray.flags[i] = 0;
      rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect8(valid, impl_->scene, &ctx.embree, &rh);
    for (size_t i = 0; i < m; ++i) {
      RayHit& out = hits[start + i];
      if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
        out = RayHit{};
        continue;
      }
      out.range = rh.ray.tfar[i];
      out.material = impl_->geom_material[rh.hit.geomID[i]];
      Eigen::Vector3f nrm(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
      const float len = nrm.norm();
      nrm = len > 0 ? Eigen::Vector3f(nrm / len) : Eigen::Vector3f(-dirs[start + i]);
      if (nrm.dot(dirs[start + i]) > 0) nrm = -nrm;
      out.normal = nrm;
    }
  }
}

}  // namespace legslam::sim
