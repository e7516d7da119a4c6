// Worlds: determinism by seed, loop geometry, terrain relief, ray casting against the terrain and objects.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include <tbb/parallel_for.h>

#include "legslam/core/error.hpp"
#include "legslam/sim/world.hpp"

namespace legslam::sim {
namespace {

// Worlds take a second or so to build: share them between tests.
const World& world(const std::string& name, uint64_t seed = 1, double length = 0.0) {
  static std::map<std::tuple<std::string, uint64_t, double>, std::unique_ptr<World>> cache;
  auto& w = cache[{name, seed, length}];
  if (!w) {
    const auto t0 = std::chrono::steady_clock::now();
    w = World::create({name, seed, length});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[world] %s seed %llu length %.0f: loop %.1f m, %zu triangles, %zu pedestrians, built in %.2f s\n",
                name.c_str(), static_cast<unsigned long long>(seed), length, w->loopLength(), w->triangleCount(),
                w->pedestrianCount(), s);
  }
  return *w;
}

RayHit castOne(const World& w, const Eigen::Vector3f& o, const Eigen::Vector3f& d, double t = 0.0,
               float max_range = 200.f) {
  RayHit hit;
  w.castRays(&o, &d, 1, max_range, t, &hit);
  return hit;
}

std::pair<double, double> loopRelief(const World& w) {
  double lo = 1e300, hi = -1e300;
  for (const auto& p : w.loop()) {
    const double z = w.groundHeight(p.x(), p.y());
    lo = std::min(lo, z), hi = std::max(hi, z);
  }
  return {lo, hi};
}

class WorldByName : public ::testing::TestWithParam<std::string> {};

TEST_P(WorldByName, SameSeedSameWorldOtherSeedOtherWorld) {
  const World& a = world(GetParam(), 1, 200);
  const auto b = World::create({GetParam(), 1, 200});
  const World& c = world(GetParam(), 2, 200);
  ASSERT_EQ(a.loop().size(), b->loop().size());
  for (size_t i = 0; i < a.loop().size(); ++i) EXPECT_EQ(a.loop()[i], b->loop()[i]) << i;
  EXPECT_EQ(a.triangleCount(), b->triangleCount());
  double max_loop_diff = 0.0, max_height_diff = 0.0;
  for (size_t i = 0; i < std::min(a.loop().size(), c.loop().size()); ++i) {
    max_loop_diff = std::max(max_loop_diff, (a.loop()[i] - c.loop()[i]).norm());
  }
  for (double x = -50; x <= 50; x += 10) {
    for (double y = -10; y <= 60; y += 10) {
      EXPECT_EQ(a.groundHeight(x, y), b->groundHeight(x, y));
      max_height_diff = std::max(max_height_diff, std::abs(a.groundHeight(x, y) - c.groundHeight(x, y)));
    }
  }
  EXPECT_GT(max_loop_diff, 1.0);
  EXPECT_GT(max_height_diff, 0.05);
  EXPECT_NE(a.triangleCount(), c.triangleCount());
  // Identical rays give identical hits in both builds.
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3f o(0, 0, 0.6f), d(std::cos(0.3f * k), std::sin(0.3f * k), -0.05f);
    const RayHit ha = castOne(a, o, d.normalized()), hb = castOne(*b, o, d.normalized());
    EXPECT_EQ(ha.range, hb.range);
    EXPECT_EQ(ha.material, hb.material);
  }
}

TEST_P(WorldByName, LoopClosesStartsAtOriginAndHasTheRequestedLength) {
  const double full = GetParam() == "factory" ? 700.0
                      : GetParam() == "park"  ? 350.0
                      : GetParam() == "city"  ? 400.0
                                              : 600.0;
  for (double length : {0.0, 300.0, 120.0}) {
    const World& w = world(GetParam(), 1, length);
    const auto& loop = w.loop();
    const double target = length > 0 ? length : full;
    EXPECT_NEAR(w.loopLength(), target, 0.1 * target) << length;
    EXPECT_EQ(loop.front(), Eigen::Vector2d::Zero());
    EXPECT_LT((loop.back() - loop.front()).norm(), 1.0);
    // Heading +x at the start; waypoints 0.5-1 m apart; no sharp turns (radius from triples 4 m apart).
    EXPECT_GT((loop[1] - loop[0]).normalized().x(), 0.99);
    double min_radius = 1e300;
    for (size_t i = 1; i < loop.size(); ++i) {
      const double step = (loop[i] - loop[i - 1]).norm();
      EXPECT_GE(step, 0.45);
      EXPECT_LE(step, 1.0);
    }
    const int n = static_cast<int>(loop.size()) - 1, k = 8;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d a = loop[(i - k + n) % n], b = loop[i], c = loop[(i + k) % n];
      const double area2 = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
      if (area2 > 1e-9) min_radius = std::min(min_radius, (b - a).norm() * (c - b).norm() * (c - a).norm() / (2 * area2));
    }
    EXPECT_GE(min_radius, 3.0) << length;
  }
}

TEST_P(WorldByName, RaysStraightDownHitTheGroundAtGroundHeight) {
  const World& w = world(GetParam());
  const Eigen::Vector4d b = w.groundBounds();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(b[0] + 1, b[2] - 1), uy(b[1] + 1, b[3] - 1);
  int ground_hits = 0;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double x = ux(rng), y = uy(rng);
    const double z = w.groundHeight(x, y);
    const RayHit hit = castOne(w, Eigen::Vector3f(x, y, z + 30.0), Eigen::Vector3f(0, 0, -1));
    ASSERT_GT(hit.range, 0.f);
    if (hit.material != Material::kGround) continue;  // under a roof or a crown
    ++ground_hits;
    worst = std::max(worst, std::abs((z + 30.0 - hit.range) - z));
    EXPECT_GT(hit.normal.z(), 0.95f);
  }
  std::printf("[ground] %s: %d downward rays on the ground, worst |hit z - groundHeight| = %.2f mm\n",
              GetParam().c_str(), ground_hits, 1e3 * worst);
  EXPECT_GT(ground_hits, 1000);
  EXPECT_LT(worst, 0.01) << "mesh deviates from groundHeight";
}

TEST_P(WorldByName, GroundNormalIsTheGradientOfGroundHeight) {
  const World& w = world(GetParam());
  for (double x = -40; x <= 40; x += 13) {
    for (double y = -5; y <= 80; y += 17) {
      const double e = 1e-4;
      const double gx = (w.groundHeight(x + e, y) - w.groundHeight(x - e, y)) / (2 * e);
      const double gy = (w.groundHeight(x, y + e) - w.groundHeight(x, y - e)) / (2 * e);
      const Eigen::Vector3d expected = Eigen::Vector3d(-gx, -gy, 1).normalized();
      EXPECT_LT((w.groundNormal(x, y) - expected).norm(), 1e-6);
    }
  }
  EXPECT_NEAR(w.groundHeight(0, 0), 0.0, 1e-12);
}

TEST_P(WorldByName, PathIsFreeOfObstaclesAndObjectsAreSeen) {
  const World& w = world(GetParam());
  std::map<Material, int> seen;
  const auto& loop = w.loop();
  for (size_t i = 0; i < loop.size(); i += 4) {
    const float z = static_cast<float>(w.groundHeight(loop[i].x(), loop[i].y()) + 0.5);
    for (int a = 0; a < 8; ++a) {
      const Eigen::Vector3f d(std::cos(a * M_PI / 4), std::sin(a * M_PI / 4), 0.f);
      const Eigen::Vector3f o(loop[i].x(), loop[i].y(), z);
      const RayHit near = castOne(w, o, d, 0.0, 1.0f);
      // (In the park people walk across the path.)
      const bool crossing = GetParam() == "park" && near.material == Material::kPedestrian;
      EXPECT_TRUE(near.range < 0 || near.material == Material::kGround || crossing)
          << "obstacle " << materialName(near.material) << " at " << near.range << " m from waypoint " << i;
      const RayHit far = castOne(w, o, d, 0.0, 100.f);
      seen[far.material]++;
    }
    // Nothing overhead lower than 2 m (the robot and its LiDAR pass under).
    const RayHit up = castOne(w, Eigen::Vector3f(loop[i].x(), loop[i].y(), z), Eigen::Vector3f(0, 0, 1), 0.0, 1.5f);
    EXPECT_LT(up.range, 0.f) << "overhead " << materialName(up.material) << " at waypoint " << i;
  }
  if (GetParam() == "factory" || GetParam() == "city") {
    EXPECT_GT(seen[Material::kBuilding], seen[Material::kNone] / 4);
    EXPECT_GT(seen[Material::kObject], 0);
  } else {
    EXPECT_GT(seen[Material::kFoliage] + seen[Material::kTrunk], 100);
    EXPECT_GT(seen[Material::kObject], 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Worlds, WorldByName, ::testing::Values("factory", "cocopark", "park", "city"));

TEST(CityWorld, FacadePillarsRepeatExactlyEveryFiveMetres) {
  // Rays to the right of the first street at 2 m, every 5 cm: where they hit a pillar (0.4 m proud of the
  // facade), the pillars' centres lie exactly 5 m apart within a building module.
  const World& w = world("city");
  std::vector<double> centres;
  double run_start = 0.0;
  bool on_pillar = false;
  for (double x = 0.0; x < 40.0; x += 0.05) {
    const double z = w.groundHeight(x, 0.0) + 2.0;
    const RayHit hit = castOne(w, Eigen::Vector3f(x, 0, z), Eigen::Vector3f(0, -1, 0), 0.0, 20.f);
    const bool pillar = hit.range > 0 && hit.material == Material::kBuilding && hit.range < 7.8f;
    if (pillar && !on_pillar) run_start = x;
    if (!pillar && on_pillar) centres.push_back(0.5 * (run_start + x - 0.05));
    on_pillar = pillar;
  }
  ASSERT_GE(centres.size(), 5u);
  int five_apart = 0;
  for (size_t i = 1; i < centres.size(); ++i) five_apart += std::abs(centres[i] - centres[i - 1] - 5.0) < 0.06;
  EXPECT_GE(five_apart, 4);
}

TEST(World, ParkRollsGentlyAndIsLinedWithTrees) {
  // The park: ~10 m of relief per 350 m of loop, slopes up to 8 deg, 30-50 trees per 100 m of path,
  // people beside and across the path; seeds vary the layout.
  for (const uint64_t seed : {1, 2, 3}) {
    const World& w = world("park", seed, 0.0);
    EXPECT_NEAR(w.loopLength(), 350.0, 20.0);
    const auto [lo, hi] = loopRelief(w);
    double max_slope = 0.0;
    for (const auto& p : w.loop()) max_slope = std::max(max_slope, std::tan(std::acos(w.groundNormal(p.x(), p.y()).z())));
    int near_path = 0;
    for (const Eigen::Vector2d& t : w.trees()) {
      double d = 1e300;
      for (const auto& p : w.loop()) d = std::min(d, (p - t).norm());
      near_path += d < 8.0;
    }
    const double per100 = 100.0 * near_path / w.loopLength();
    std::printf("[park] seed %llu: relief %.1f m, max slope %.1f deg, %.0f trees per 100 m within 8 m of the path, "
                "%zu pedestrians\n",
                static_cast<unsigned long long>(seed), hi - lo, std::atan(max_slope) * 180 / M_PI, per100,
                w.pedestrianCount());
    EXPECT_GT(hi - lo, 5.0);
    EXPECT_LT(hi - lo, 12.0);
    EXPECT_LT(max_slope, std::tan(8.5 * M_PI / 180));
    EXPECT_GT(max_slope, std::tan(3.0 * M_PI / 180));
    EXPECT_GE(per100, 30.0);
    EXPECT_LE(per100, 50.0);
    EXPECT_GE(w.pedestrianCount(), 30u);
    EXPECT_TRUE(w.openCanopies());
  }
  EXPECT_NE(world("park", 1).loop()[100], world("park", 2).loop()[100]);
}

TEST(World, OperatorWalksWhereThePathFunctionPutsIt) {
  WorldConfig c{"park", 1, 100};
  c.operator_offset_m = 1.5;
  const auto w = World::create(c);
  const Eigen::Vector2d p = w->loop()[40];
  const double z = w->groundHeight(p.x(), p.y()) + 1.0;
  const Eigen::Vector3f o(p.x(), p.y() - 3.0, z), d(0, 1, 0);
  // Before its path is known the operator is nowhere; then it stands 3 m ahead of this ray's origin at t = 5.
  const RayHit before = castOne(*w, o, d, 5.0, 2.9f);
  w->setOperatorPath([&](double t) { return t < 10 ? p : Eigen::Vector2d(p + Eigen::Vector2d(50, 0)); });
  const RayHit at = castOne(*w, o, d, 5.0, 10.f), away = castOne(*w, o, d, 12.0, 10.f);
  EXPECT_NE(before.material, Material::kPedestrian);
  EXPECT_EQ(at.material, Material::kPedestrian);
  EXPECT_NEAR(at.range, 3.0 - 0.25, 0.05);
  EXPECT_FALSE(away.material == Material::kPedestrian && std::abs(away.range - at.range) < 0.01);
  // A world made without an operator has none to place.
  EXPECT_THROW(World::create({"park", 1, 100})->setOperatorPath([](double) { return Eigen::Vector2d::Zero(); }), Error);
}

TEST(World, FactoryIsNearlyFlatAndCocoparkIsHilly) {
  const World& f = world("factory");
  const Eigen::Vector4d b = f.groundBounds();
  double lo = 1e300, hi = -1e300;
  for (double x = b[0]; x <= b[2]; x += 2) {
    for (double y = b[1]; y <= b[3]; y += 2) {
      lo = std::min(lo, f.groundHeight(x, y)), hi = std::max(hi, f.groundHeight(x, y));
    }
  }
  std::printf("[relief] factory over the meshed area: %.2f m\n", hi - lo);
  EXPECT_LT(hi - lo, 5.0);
  EXPECT_GT(hi - lo, 0.5);  // not perfectly flat: gentle undulation

  const World& c = world("cocopark");
  const auto [clo, chi] = loopRelief(c);
  double max_slope = 0.0;
  for (const auto& p : c.loop()) max_slope = std::max(max_slope, std::tan(std::acos(c.groundNormal(p.x(), p.y()).z())));
  std::printf("[relief] cocopark along the loop: %.2f m, max slope %.1f %%\n", chi - clo, 100 * max_slope);
  EXPECT_GT(chi - clo, 10.0);
  EXPECT_LT(chi - clo, 20.0);
  EXPECT_LT(max_slope, 0.12);
  EXPECT_GT(max_slope, 0.05);
}

// Fraction of horizontal rays (16 directions, 0.5 m above the ground, 25 m reach) that hit something standing.
double structureSeen(const World& w, const Eigen::Vector2d& p) {
  const float z = static_cast<float>(w.groundHeight(p.x(), p.y()) + 0.5);
  int hits = 0;
  for (int a = 0; a < 16; ++a) {
    const Eigen::Vector3f d(std::cos(a * M_PI / 8), std::sin(a * M_PI / 8), 0.f);
    const RayHit h = castOne(w, Eigen::Vector3f(p.x(), p.y(), z), d, 0.0, 25.f);
    hits += h.range > 0 && h.material != Material::kGround;
  }
  return hits / 16.0;
}

TEST(World, FactoryHasStreetsLinedWithBuildingsAndOpenYards) {
  const World& w = world("factory");
  const auto& loop = w.loop();
  // Per 10 m stretch of the loop: the mean fraction of horizontal rays that hit structure.
  std::vector<double> stretch;
  for (size_t i = 0; i + 20 < loop.size(); i += 20) {
    double sum = 0;
    for (size_t k = i; k < i + 20; k += 4) sum += structureSeen(w, loop[k]);
    stretch.push_back(sum / 5);
  }
  // Longest run of open stretches (< 25 % of the rays hit anything within 25 m) and of built-up ones (> 50 %).
  int open_run = 0, built = 0, run = 0;
  for (double f : stretch) {
    run = f < 0.25 ? run + 1 : 0;
    open_run = std::max(open_run, run);
    built += f > 0.5;
  }
  std::printf("[factory] longest open stretch %d m, built-up stretches %d of %zu\n", 10 * open_run, built,
              stretch.size());
  EXPECT_GE(open_run, 3);                         // a yard of >= 30 m where pitch and z are weakly constrained
  EXPECT_GT(built, static_cast<int>(stretch.size()) / 3);  // but mostly streets between warehouses
}

TEST(World, FactoryFacadesRepeatRegularPillars) {
  const World& w = world("factory");
  // Walk 300 m of the loop at 0.1 m steps looking sideways at 1 m height; a pillar shows as a run of returns
  // 0.3-0.5 m closer than the wall on both sides of it.
  std::vector<double> spacings;
  for (double side : {-1.0, 1.0}) {
    std::vector<std::pair<double, float>> samples;  // arc length, range to a building (or -1)
    double s = 0.0;
    for (size_t i = 1; i < w.loop().size() && s < 300.0; ++i) {
      const Eigen::Vector2d a = w.loop()[i - 1], b = w.loop()[i];
      const Eigen::Vector2d t = (b - a).normalized();
      for (double u = 0; u < (b - a).norm(); u += 0.1) {
        const Eigen::Vector2d p = a + u * t;
        const Eigen::Vector3f o(p.x(), p.y(), w.groundHeight(p.x(), p.y()) + 1.0);
        const Eigen::Vector3f d(-side * t.y(), side * t.x(), 0.f);
        const RayHit h = castOne(w, o, d, 0.0, 20.f);
        samples.push_back({s + u, h.material == Material::kBuilding ? h.range : -1.f});
      }
      s += (b - a).norm();
    }
    double last_pillar = -1e9;
    for (size_t k = 3; k + 8 < samples.size(); ++k) {  // pillars are 0.6 m wide: wall again 0.8 m later
      const float r = samples[k].second, before = samples[k - 3].second, after = samples[k + 8].second;
      const bool start = r > 0 && samples[k - 1].second > 0 && samples[k - 1].second - r > 0.3f &&
                         samples[k - 1].second - r < 0.5f && before > 0 && after > 0 && std::abs(before - after) < 0.3f;
      if (!start) continue;
      if (samples[k].first - last_pillar < 10.0) spacings.push_back(samples[k].first - last_pillar);
      last_pillar = samples[k].first;
    }
  }
  ASSERT_GT(spacings.size(), 10u);
  int regular = 0;
  for (double d : spacings) regular += d > 3.8 && d < 7.2;
  std::printf("[factory] %zu pillar spacings along 2 x 300 m of facade, %d within 4-7 m\n", spacings.size(), regular);
  EXPECT_GT(regular, 0.8 * spacings.size());
}

TEST(World, CastingFromManyThreadsGivesTheSerialAnswer) {
  const World& w = world("cocopark");
  const size_t n = 20000;
  std::vector<Eigen::Vector3f> o(n), d(n);
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  for (size_t i = 0; i < n; ++i) {
    const auto& p = w.loop()[i % w.loop().size()];
    o[i] = Eigen::Vector3f(p.x(), p.y(), w.groundHeight(p.x(), p.y()) + 0.7);
    d[i] = Eigen::Vector3f(g(rng), g(rng), 0.3f * g(rng)).normalized();
  }
  std::vector<RayHit> serial(n), parallel(n);
  w.castRays(o.data(), d.data(), n, 100.f, 4.0, serial.data());
  tbb::parallel_for(size_t{0}, n / 16, [&](size_t b) {
    w.castRays(o.data() + 16 * b, d.data() + 16 * b, 16, 100.f, 4.0, parallel.data() + 16 * b);
  });
  int hit = 0;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(serial[i].range, parallel[i].range) << i;
    ASSERT_EQ(serial[i].material, parallel[i].material) << i;
    hit += serial[i].range > 0;
  }
  EXPECT_GT(hit, static_cast<int>(n) / 3);
}

TEST(World, PedestriansMoveWithTime) {
  const World& w = world("cocopark");
  ASSERT_GE(w.pedestrianCount(), 12u);
  // Look horizontally across the path everywhere at two times 3 s apart: pedestrians are hit, and where they
  // are changes with t while the static scene stays.
  int hits_t0 = 0, changed = 0, static_changed = 0;
  const auto& loop = w.loop();
  for (size_t i = 0; i < loop.size(); i += 2) {
    const float z = static_cast<float>(w.groundHeight(loop[i].x(), loop[i].y()) + 1.0);
    for (double side : {-1.0, 1.0}) {
      const Eigen::Vector2d t = (loop[(i + 1) % loop.size()] - loop[i]).normalized();
      const Eigen::Vector3f d(-side * t.y(), side * t.x(), 0.f);
      const Eigen::Vector3f o(loop[i].x(), loop[i].y(), z);
      const RayHit a = castOne(w, o, d, 10.0, 5.f), b = castOne(w, o, d, 13.0, 5.f);
      hits_t0 += a.material == Material::kPedestrian;
      if ((a.material == Material::kPedestrian) != (b.material == Material::kPedestrian)) ++changed;
      if (a.material != Material::kPedestrian && b.material != Material::kPedestrian && a.range != b.range) {
        ++static_changed;
      }
    }
  }
  EXPECT_GT(hits_t0, 5);
  EXPECT_GT(changed, 5);
  EXPECT_EQ(static_changed, 0);
}

TEST(World, BadNameOrLengthIsAnErrorNamingIt) {
  try {
    World::create({"moon", 1, 0});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'moon'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("factory, cocopark, park, city or flat"), std::string::npos) << e.what();
  }
  try {
    World::create({"factory", 1, 10});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("length_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace legslam::sim
