#pragma once
// Private to the world generators: the geometric description a generator produces (terrain, triangle meshes by
// material, pedestrians) and the small tools they share. World::create turns it into an Embree scene.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "legslam/sim/world.hpp"

namespace legslam::sim {

/// Deterministic random numbers for world generation (splitmix64; independent of the standard library's
/// distribution implementations, so a seed builds the same world everywhere).
class WorldRng {
 public:
  explicit WorldRng(uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * 0x1.0p-53; }  ///< [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  int uniformInt(int a, int b) { return a + static_cast<int>(uniform() * (b - a + 1)); }  ///< [a, b]
  bool bernoulli(double p) { return uniform() < p; }
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

/// Smooth terrain: a plane, Gaussian hills and plane waves. Height and gradient are analytic.
struct Terrain {
  struct Hill {
    Eigen::Vector2d centre;
    double amplitude, sigma;
  };
  struct Wave {
    Eigen::Vector2d k;  ///< wave vector, rad/m
    double amplitude, phase;
  };
  Eigen::Vector2d slope{Eigen::Vector2d::Zero()};
  std::vector<Hill> hills;
  std::vector<Wave> waves;
  double offset = 0.0;  ///< subtracted so that height(0, 0) == 0

  double height(double x, double y) const;
  Eigen::Vector2d gradient(double x, double y) const;
  /// Multiplies every relief component (slope, hills, waves) by s and re-zeroes the origin.
  void scaleRelief(double s);
  void zeroAtOrigin();
};

/// Triangle soup of one material.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;

  /// Box with centre c, half extents h (along its own axes) and yaw about z.
  void addBox(const Eigen::Vector3d& c, const Eigen::Vector3d& h, double yaw);
  /// Vertical prism approximating a cylinder from base (centre of the bottom face) up by height.
  void addCylinder(const Eigen::Vector3d& base, double radius, double height, int sides);
  /// Closed blob: an icosphere (subdivided `levels` times) scaled to radii and randomly dented by up to
  /// `roughness` of its radius.
  void addBlob(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double roughness, int levels,
               WorldRng& rng);
  /// Heightfield grid over [x0, x1] x [y0, y1] with square cells of `cell` metres.
  void addHeightfield(const Terrain& terrain, double x0, double y0, double x1, double y1, double cell);
};

/// A pedestrian walking back and forth along the segment a-b, or along a polyline `path` when it has two or more
/// points (a walker following the park's path), as a vertical cylinder standing on the terrain.
struct Pedestrian {
  Eigen::Vector2d a{Eigen::Vector2d::Zero()}, b{Eigen::Vector2d::Zero()};
  double speed = 1.3;  ///< m/s
  double phase = 0.0;  ///< s, offset of its walk cycle
  double radius = 0.25, height = 1.75;
  std::vector<Eigen::Vector2d> path;  ///< overrides a-b when it has two or more points
  Eigen::Vector2d positionAt(double t) const;
  /// xy bounds of everywhere it walks: (min_x, min_y, max_x, max_y).
  Eigen::Vector4d extent() const;
};

constexpr int kMaterialCount = 7;

/// Everything a generator decides; World::create builds the ray-casting scene from it.
struct WorldDescription {
  std::string name;
  std::vector<Eigen::Vector2d> loop;
  Terrain terrain;
  std::array<TriangleMesh, kMaterialCount> meshes;  ///< indexed by Material
  std::vector<Pedestrian> pedestrians;
  std::vector<Eigen::Vector2d> trees;  ///< trunk positions (the park world records them)
  /// Tree crowns are open (rays pass through gaps and return from inside, LidarSimConfig's canopy model)
  /// rather than dense surfaces.
  bool open_canopies = false;
  /// An operator escorting the robot (WorldConfig::operator_offset_m): a pedestrian whose position the
  /// simulator supplies once the robot's motion is known (World::setOperatorPath).
  bool has_operator = false;
  Eigen::Vector4d ground_bounds{Eigen::Vector4d::Zero()};  ///< min_x, min_y, max_x, max_y
  TriangleMesh& mesh(Material m) { return meshes[static_cast<int>(m)]; }
};

// --- loops (world_loop.cpp) ---
/// Resamples a closed polyline (first == last) at `spacing` metres; the result starts and ends at the same point.
std::vector<Eigen::Vector2d> resampleClosed(const std::vector<Eigen::Vector2d>& dense, double spacing);
/// A closed path around a polygon (corners in order, not repeated) with corners rounded to `radius`, starting at
/// the middle of the edge corners[0] -> corners[1]. Dense (0.1 m) points, first == last.
std::vector<Eigen::Vector2d> roundedPolygon(const std::vector<Eigen::Vector2d>& corners, double radius);
double polylineLength(const std::vector<Eigen::Vector2d>& path);
/// Smallest turn radius along a path (from triples of points `stride` apart).
double minTurnRadius(const std::vector<Eigen::Vector2d>& path, int stride);
/// Moves and rotates a closed path so that it starts at (0, 0) heading along +x.
void normalizeStart(std::vector<Eigen::Vector2d>& path);
/// Distance from p to the closest point of the loop (brute force over its points; loops are ~1000 points).
double distanceToLoop(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& p);
/// Point, unit tangent and left normal of the loop at arc length s (wraps around).
struct LoopFrame {
  Eigen::Vector2d p, tangent, left;
};
LoopFrame loopFrameAt(const std::vector<Eigen::Vector2d>& loop, double s);
/// A wobbly closed path about `target` metres long (a circle with random low harmonics, softened until its turn
/// radii are >= 4 m), starting at (0, 0) heading +x; the paths of the park worlds.
std::vector<Eigen::Vector2d> wobblyLoop(WorldRng& rng, double target);

/// Free ground for placing objects: away from the path and from what was placed before.
struct Placer {
  const std::vector<Eigen::Vector2d>& loop;
  std::vector<std::pair<Eigen::Vector2d, double>> discs;  ///< occupied ground: centre, radius
  bool free(const Eigen::Vector2d& p, double radius, double path_clearance) const {
    if (distanceToLoop(loop, p) < path_clearance + radius) return false;
    for (const auto& [c, r] : discs) {
      if ((c - p).norm() < r + radius) return false;
    }
    return true;
  }
};

// --- park furniture (world_furniture.cpp), standing on the terrain ---
/// A bench centred at c beside the path at loop frame f, its back on the `side` (+1 left, -1 right) away from it.
void addBench(TriangleMesh& mesh, const Terrain& terrain, const LoopFrame& f, double side, const Eigen::Vector2d& c);
/// A bike rack of `bars` inverted-U bars 0.9 m apart along the path from f, perpendicular to it, with their legs
/// `inner` and `outer` (= inner + 0.7) metres from the path on the `side`.
void addBikeRack(TriangleMesh& mesh, const Terrain& terrain, const LoopFrame& f, double side, double inner,
                 double outer, int bars);

// --- generators (world_factory.cpp, world_cocopark.cpp, world_park.cpp, world_flat.cpp, world_city.cpp) ---
WorldDescription buildFactory(const WorldConfig& config);
WorldDescription buildCocopark(const WorldConfig& config);
WorldDescription buildPark(const WorldConfig& config);
WorldDescription buildFlat(const WorldConfig& config);
WorldDescription buildCity(const WorldConfig& config);
constexpr double kFlatFullLength = 100.0;  ///< default loop length of the flat world
constexpr double kFlatWallMargin = 15.0;   ///< walls stand this far outside the loop's bounding box

/// Meshes the terrain over the loop's bounding box plus `margin` and records the bounds.
void addGround(WorldDescription& world, double margin, double cell);

/// Oriented rectangles in the plane, for keeping buildings apart.
struct Footprint {
  Eigen::Vector2d centre;
  Eigen::Vector2d half;  ///< half extents along its axes
  double yaw;
  bool overlaps(const Footprint& o, double clearance) const;
  /// Smallest distance from the loop's points to this rectangle (0 inside).
  double distanceTo(const std::vector<Eigen::Vector2d>& loop) const;
  /// Min and max terrain height at the corners and centre.
  std::pair<double, double> heightRange(const Terrain& terrain) const;
};

// --- streets (world_street.cpp) ---
/// Box given in a building's frame (x along the street, y to the left of the street direction) at `centre`, `yaw`.
void addLocalBox(TriangleMesh& mesh, const Eigen::Vector2d& centre, double yaw, const Eigen::Vector3d& local,
                 const Eigen::Vector3d& half);
/// A block from `base` to `top` on footprint `fp` whose street facade (on the `side`, +1 left of the street)
/// carries pillars every `pillar_spacing` metres, window ledges and a parapet.
void addWarehouse(TriangleMesh& mesh, const Footprint& fp, double side, double base, double top,
                  double pillar_spacing);
/// An 8 m lamp post standing on the terrain at p, its arm reaching towards `yaw_to_street`.
void addLampPost(TriangleMesh& mesh, const Terrain& terrain, const Eigen::Vector2d& p, double yaw_to_street);

}  // namespace legslam::sim
