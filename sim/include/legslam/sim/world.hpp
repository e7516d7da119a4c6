#pragma once
// Procedurally generated simulation worlds (terrain mesh, buildings, trees, moving pedestrians), ray cast with
// Embree. A world is a pure function of its WorldConfig: the same config always builds the same world.
//  - factory: ~700 m loop of grid-aligned streets (16-20 m wide) on nearly flat ground (3.5 m relief over the
//    meshed area, slopes < 5 %), lined with warehouses 10-20 m tall whose street facades repeat (pillars every
//    4-7 m, window ledges, parapets); alleys and wider gaps; two open yards (~50 m of loop each, no building
//    within 25 m) with a few containers and lamp posts, where pitch and z are weakly constrained.
//  - cocopark: ~600 m wobbly loop over parkland with ~15 m of relief along the path and slopes up to ~11 %;
//    trees lining the path and scattered (trunk cylinders, dented foliage blobs), benches, bike racks of thin
//    bars, lamp posts, and ~36 pedestrians pacing back and forth beside the path (analytic cylinders at time t).
//  - park: a loop through a public park (seeds vary the layout): rolling grass hills (~10 m of relief per
//    350 m of loop, slopes up to 8 deg), 30-50 trees per 100 m of path whose open crowns rays partly pass
//    into, sparse benches, lamps and bike racks, one hut, and people walking beside and across the path.
//  - city: a ~400 m loop around one city block on level streets, as repetitive as streets get: identical
//    building modules (30 m, pillars exactly every 5 m) with 4 m alleys, lamp posts every 15 m, parked cars with
//    a few gaps, crossroads at the corners; the scene for testing that loop closure is not fooled.
//  - flat: the oracle world for sensor tests (see WorldConfig::name).
// The ground is a 1 m heightfield mesh of the analytic terrain (2 m in the flat world).
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace legslam::sim {

struct WorldConfig {
  /// "factory", "cocopark", "park", "city", or "flat" (a level plane z = 0 inside four walls 15 m outside the loop's bounding
  /// box, 20 m tall: surfaces known in closed form, for sensor tests and calibration studies; loop 100 m).
  std::string name = "factory";
  uint64_t seed = 1;             ///< everything random in the world is drawn from this seed
  /// 0 = the world's full loop length (~700 m factory, ~600 m cocopark); otherwise the loop (and the terrain
  /// relief with it, so slopes keep their character) is scaled to about this length.
  double length_m = 0.0;
  /// m, 0 = none: an operator walks this far to the robot's left, at its pace, as a person escorting a robot on
  /// a test walk does (the simulator places it along the robot's motion: World::setOperatorPath).
  double operator_offset_m = 0.0;
};

/// What a ray hit; drives the LiDAR's intensity and noise model.
enum class Material : uint8_t { kNone = 0, kGround, kBuilding, kFoliage, kTrunk, kObject /*racks, benches*/, kPedestrian };

/// Lower-case name of a material ("ground", "foliage", ...).
const char* materialName(Material m);

struct RayHit {
  float range = -1.f;  ///< distance along the (unit) ray, -1 when nothing was hit within max_range
  Material material = Material::kNone;
  Eigen::Vector3f normal{Eigen::Vector3f::Zero()};  ///< unit surface normal at the hit, facing the ray origin
};

class World {
 public:
  /// Builds a world; throws legslam::Error("unknown world 'x': expected factory, cocopark, park or flat") for a bad name
  /// and legslam::Error naming length_m when it is negative or too short to hold a loop (< 50 m).
  static std::unique_ptr<World> create(const WorldConfig& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const std::string& name() const;
  const WorldConfig& config() const;

  /// Closed path the robot walks: centreline waypoints in the xy plane, 0.5 m apart, first == last == (0, 0).
  /// Turn radii >= 3 m; the first segment heads along +x.
  const std::vector<Eigen::Vector2d>& loop() const;
  double loopLength() const;

  /// Terrain height at (x, y): a smooth (C-infinity) function, equal to the ray-cast ground mesh to < 1 cm
  /// inside the meshed area (the loop's bounding box plus a margin). groundHeight(0, 0) == 0.
  double groundHeight(double x, double y) const;
  /// Upward unit normal of the smooth terrain at (x, y).
  Eigen::Vector3d groundNormal(double x, double y) const;

  /// Axis-aligned xy bounds of the meshed ground: (min_x, min_y, max_x, max_y).
  Eigen::Vector4d groundBounds() const;

  /// Ray casting at time t (pedestrians move with t). dirs must be unit vectors. const and thread-safe:
  /// callers may cast from many threads at once.
  void castRays(const Eigen::Vector3f* origins, const Eigen::Vector3f* dirs, size_t n, float max_range, double t,
                RayHit* hits) const;

  /// Number of triangles in the static scene, number of moving pedestrians (for reports and tests).
  size_t triangleCount() const;
  size_t pedestrianCount() const;
  /// Trunk positions of the trees, where the world records them (park); empty otherwise.
  const std::vector<Eigen::Vector2d>& trees() const;
  /// True when tree crowns are open (park): rays pass through gaps or return from inside the crown (the LiDAR
  /// simulator's canopy model); otherwise foliage is a surface with extra range noise.
  bool openCanopies() const;
  /// The operator's position over time (xy; it stands on the terrain). Only for worlds created with
  /// operator_offset_m > 0; call before casting rays (not thread-safe against concurrent casts).
  void setOperatorPath(std::function<Eigen::Vector2d(double)> position);

  struct Impl;  ///< defined in sim/src/world.cpp

 private:
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace legslam::sim
