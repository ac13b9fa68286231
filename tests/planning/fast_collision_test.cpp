// The collision model's fast path (spheres over the cylinders, exact box tests, a box tree over
// the world) against FCL alone: the same answer on thousands of configurations near and far from
// the world, with and without margin, held part, ignored bodies and non-box obstacles; and the
// primitives it is made of.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "planning/collision_primitives.h"
#include "tests/planning/arm_fixture.h"

namespace evb::planning {
namespace {

using testing::testGeometry;
using testing::testKinematics;

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(CollisionPrimitives, BoxOverlapAgreesWithSampledPointsAndSeparatingPlanes) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int overlapping = 0, separated = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Obb a, b;
    a.R = randomRotation(rng);
    b.R = randomRotation(rng);
    a.half = Eigen::Vector3d(0.05 + 0.2 * std::abs(u(rng)), 0.02 + 0.1 * std::abs(u(rng)),
                             0.005 + 0.05 * std::abs(u(rng)));
    b.half = Eigen::Vector3d(0.05 + 0.2 * std::abs(u(rng)), 0.02 + 0.1 * std::abs(u(rng)),
                             0.005 + 0.05 * std::abs(u(rng)));
    b.center = 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const bool overlap = obbsOverlap(a, b);
    EXPECT_EQ(overlap, obbsOverlap(b, a));
    // A point of b inside a proves overlap.
    bool witness = false;
    for (int k = 0; k < 400 && !witness; ++k) {
      const Eigen::Vector3d p =
          b.center + b.R * Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(b.half);
      witness = squaredDistanceToObb(p, a) == 0.0;
    }
    if (witness) {
      EXPECT_TRUE(overlap) << "trial " << trial;
    }
    // A separating face plane of either box proves the opposite.
    bool plane = false;
    for (const auto* box : {&a, &b}) {
      const Obb& other = box == &a ? b : a;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d n = box->R.col(i);
        const double centre = n.dot(other.center - box->center);
        const double other_extent = (other.R.transpose() * n).cwiseAbs().dot(other.half);
        if (std::abs(centre) > box->half[i] + other_extent) plane = true;
      }
    }
    if (plane) {
      EXPECT_FALSE(overlap) << "trial " << trial;
    }
    overlap ? ++overlapping : ++separated;
  }
  EXPECT_GT(overlapping, 500);
  EXPECT_GT(separated, 500);
}

TEST(CollisionPrimitives, SpheresCoverTheWholeCylinderAndBulgeLittle) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const auto& [radius, half_length] :
       std::vector<std::pair<double, double>>{{0.08, 0.10}, {0.02, 0.03}, {0.11, 0.02}}) {
    const CylinderCover cover = coverCylinder(radius, half_length, 0.05);
    EXPECT_LE(cover.radius, 1.05 * radius + 1e-12);
    // The inner spheres lie inside the cylinder and reach both end faces.
    ASSERT_FALSE(cover.inner_z.empty());
    EXPECT_LE(cover.inner_radius, radius + 1e-12);
    for (double z : cover.inner_z) EXPECT_LE(std::abs(z) + cover.inner_radius, half_length + 1e-12);
    EXPECT_NEAR(cover.inner_z.back() + cover.inner_radius, half_length, 1e-12);
    for (int k = 0; k < 20000; ++k) {
      // Points on the cylinder's surface are the hardest to cover.
      const double phi = 2 * M_PI * u(rng);
      const double rho = k % 2 == 0 ? radius : radius * std::sqrt(u(rng));
      const Eigen::Vector3d p(rho * std::cos(phi), rho * std::sin(phi),
                              (2 * u(rng) - 1) * half_length);
      double best = 1e9;
      for (double z : cover.z) best = std::min(best, (p - Eigen::Vector3d(0, 0, z)).norm());
      ASSERT_LE(best, cover.radius + 1e-12) << "radius " << radius << " point " << p.transpose();
    }
  }
}

TEST(CollisionPrimitives, BoxTreeFindsExactlyTheOverlappingBoxes) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-2.0, 2.0), s(0.01, 0.4);
  std::vector<Aabb> boxes;
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3d c(u(rng), u(rng), u(rng)), h(s(rng), s(rng), s(rng));
    boxes.push_back({c - h, c + h});
  }
  BoxTree tree;
  tree.build(boxes);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3d c(u(rng), u(rng), u(rng)), h(s(rng), s(rng), s(rng));
    const Aabb query{c - h, c + h};
    std::set<int> expected, found;
    for (std::size_t i = 0; i < boxes.size(); ++i)
      if (boxes[i].overlaps(query)) expected.insert(static_cast<int>(i));
    tree.anyOverlapping(query, [&](int i) {
      EXPECT_TRUE(found.insert(i).second) << "visited twice";
      return false;
    });
    EXPECT_EQ(found, expected);
  }
}

// Two models of the same cell, one deciding with the fast tests first, one with FCL alone.
class FastCollision : public ::testing::Test {
 protected:
  FastCollision()
      : scene_(testing::makeArmTestScene(testGeometry())),
        fast_(testKinematics()),
        exact_(testKinematics(), CollisionOptions{0.01, false}) {
    // Obstacles that are not boxes: a cylinder on the tray and a mesh (a tetrahedron) beside it.
    sim::SceneBody post;
    post.id = 500;
    post.name = "post";
    post.kind = sim::BodyKind::kObstacle;
    sim::Shape cylinder;
    cylinder.kind = sim::Shape::Kind::kCylinder;
    cylinder.radius_m = 0.04;
    cylinder.length_m = 0.3;
    cylinder.X_BS.translation() = Eigen::Vector3d(0.1, -0.3, 0.70);
    post.shapes.push_back(cylinder);
    auto mesh = std::make_shared<sim::TriangleMesh>();
    mesh->vertices = {{0, 0, 0}, {0.15f, 0, 0}, {0, 0.15f, 0}, {0, 0, 0.15f}};
    mesh->triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    sim::Shape tetra;
    tetra.kind = sim::Shape::Kind::kMesh;
    tetra.mesh = mesh;
    tetra.X_BS.translation() = Eigen::Vector3d(-0.3, -0.25, 0.56);
    post.shapes.push_back(tetra);
    scene_.scene.bodies.push_back(post);
    for (CollisionModel* m : {&fast_, &exact_}) m->setScene(scene_.scene);
  }
  void setBase(const sim::Pose2& base) {
    fast_.setBasePose(base);
    exact_.setBasePose(base);
  }
  void attach(const PartGeometry& part, const Eigen::Isometry3d& X_EO) {
    fast_.attachPart(part.shapes_O, X_EO);
    exact_.attachPart(part.shapes_O, X_EO);
  }
  void detach() {
    fast_.detachPart();
    exact_.detachPart();
  }

  // Compares the models on `n` configurations: uniform in the joint limits, and near the tray
  // (the cup pointing down at random points 0-6 cm above its floor, where contacts are close).
  void compare(int n, const CheckOptions& check, std::mt19937& rng, int& colliding, int& total) {
    const Kinematics& kin = testKinematics();
    const ArmLimits& lim = kin.limits();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    IkOptions ik;
    ik.free_axis_rotation = true;
    ik.max_seeds = 2;
    for (int i = 0; i < n; ++i) {
      ArmConfig q;
      if (i % 2 == 0) {
        for (int j = 0; j < kArmDof; ++j)
          q[j] = lim.lower_rad[j] + u(rng) * (lim.upper_rad[j] - lim.lower_rad[j]);
      } else {
        const Eigen::Vector3d p_W(-0.6 + 1.2 * u(rng), -0.55 + 0.5 * u(rng), 0.55 + 0.06 * u(rng));
        const IkResult r = kin.solveIk(fast_.X_WB().inverse() * testing::cupDownAt(p_W),
                                       testing::lookAtTable(scene_), ik);
        if (!r.ok) continue;
        q = r.q;
      }
      ++total;
      const bool exact_valid = exact_.isValid(q, check);
      const bool fast_valid = fast_.isValid(q, check);
      // Never free where FCL finds a collision; and no collision FCL does not find either.
      ASSERT_EQ(fast_valid, exact_valid) << "q = " << q.transpose();
      if (!exact_valid) ++colliding;
    }
  }

  testing::ArmTestScene scene_;
  CollisionModel fast_;
  CollisionModel exact_;
};

TEST_F(FastCollision, AgreesWithFclOnRandomAndNearContactConfigurations) {
  std::mt19937 rng(11);
  int colliding = 0, total = 0;
  for (const sim::Pose2& base : scene_.grasp_base_poses) {
    setBase(base);
    CheckOptions margin, contact;
    contact.use_margin = false;
    CheckOptions ignoring = contact;
    ignoring.ignored_body_ids = {scene_.parts[0].body_id, scene_.parts[3].body_id};
    ignoring.cup_contact_body_ids = {scene_.parts[1].body_id};
    CheckOptions world_only = margin;
    world_only.check_self = false;
    for (const CheckOptions* check : {&margin, &contact, &ignoring, &world_only})
      compare(400, *check, rng, colliding, total);
  }
  EXPECT_GT(colliding, total / 5);
  EXPECT_LT(colliding, total * 4 / 5);
  // The fast tests decide most queries on their own; FCL is left the pairs they cannot (mostly
  // the wrist's links 5 and 7 just touching, and the post and the mesh, which are no boxes).
  const CollisionStats& stats = fast_.stats();
  EXPECT_GT(stats.queries, 0u);
  EXPECT_LT(static_cast<double>(stats.exact_pairs), 0.15 * static_cast<double>(stats.queries));
}

TEST_F(FastCollision, AgreesWithFclWithAHeldPart) {
  std::mt19937 rng(12);
  int colliding = 0, total = 0;
  for (const sim::PartClass part_class : sim::kAllPartClasses) {
    const PartGeometry& part = testGeometry().at(part_class);
    Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();
    X_EO.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X_EO.translation() = Eigen::Vector3d(0.01, -0.02, part.height_m);
    attach(part, X_EO);
    for (const sim::Pose2& base : {scene_.grasp_base_poses[1], scene_.bins[0].place_base_pose}) {
      setBase(base);
      CheckOptions margin, contact;
      contact.use_margin = false;
      compare(300, margin, rng, colliding, total);
      compare(300, contact, rng, colliding, total);
    }
    detach();
  }
  EXPECT_GT(colliding, total / 5);
  EXPECT_LT(colliding, total * 4 / 5);
}

}  // namespace
}  // namespace evb::planning
