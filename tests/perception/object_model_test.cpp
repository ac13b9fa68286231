// The model assets: each .cao describes exactly the solid of assets/parts/catalog.json, is closed
// and outward-oriented; the init points lie on it and are spread out; malformed files are named.
#include "perception/object_model.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "perception/perception_error.h"
#include "tests/perception/tray_scene.h"

namespace evb::perception {
namespace {

const std::string kModels = defaultModelsDir(EVB_SOURCE_ROOT);

bool insideUnion(const test::CatalogClass& spec, const Eigen::Vector3d& p) {
  for (const auto& b : spec.boxes) {
    if (((p - b.center_O).cwiseAbs() - 0.5 * b.size).maxCoeff() < 0.0) return true;
  }
  return false;
}

// Point in polygon of a planar face, in the face's own 2D frame.
bool insideFace(const ModelFace& face, const Eigen::Vector3d& q) {
  const Eigen::Vector3d e1 = (face.vertices[1] - face.vertices[0]).normalized();
  const Eigen::Vector3d e2 = face.normal_O.cross(e1);
  const auto to2d = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector2d((v - face.vertices[0]).dot(e1), (v - face.vertices[0]).dot(e2));
  };
  const Eigen::Vector2d p = to2d(q);
  bool inside = false;
  for (std::size_t i = 0, j = face.vertices.size() - 1; i < face.vertices.size(); j = i++) {
    const Eigen::Vector2d a = to2d(face.vertices[i]), b = to2d(face.vertices[j]);
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

// Ray casting along a direction no face of a box-like solid is parallel to.
bool insideModel(const ObjectModel& model, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.2137, 0.3719, 0.9031).normalized();
  int crossings = 0;
  for (const auto& face : model.faces) {
    const double denom = face.normal_O.dot(d);
    if (std::abs(denom) < 1e-12) continue;
    const double t = face.normal_O.dot(face.vertices[0] - p) / denom;
    if (t > 0.0 && insideFace(face, p + t * d)) ++crossings;
  }
  return crossings % 2 == 1;
}

class ModelPerClass : public ::testing::TestWithParam<sim::PartClass> {};

TEST_P(ModelPerClass, CaoSolidEqualsTheCatalogueBoxes) {
  const auto model = ObjectModel::load(kModels, GetParam());
  const auto spec = test::readCatalogClass(test::catalogPath(EVB_SOURCE_ROOT), GetParam());
  // Every cell of the grid spanned by all box and model coordinates is inside both or neither.
  std::array<std::set<double>, 3> cuts;
  const auto addCut = [&](const Eigen::Vector3d& v) {
    for (int k = 0; k < 3; ++k) cuts[k].insert(std::round(v[k] * 1e6) / 1e6);
  };
  for (const auto& v : model.vertices_O) addCut(v);
  for (const auto& b : spec.boxes) {
    addCut(b.center_O - 0.5 * b.size);
    addCut(b.center_O + 0.5 * b.size);
  }
  const std::vector<double> xs(cuts[0].begin(), cuts[0].end()), ys(cuts[1].begin(), cuts[1].end()),
      zs(cuts[2].begin(), cuts[2].end());
  double union_volume = 0.0;
  int cells = 0;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    for (std::size_t j = 0; j + 1 < ys.size(); ++j) {
      for (std::size_t k = 0; k + 1 < zs.size(); ++k) {
        const Eigen::Vector3d c(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]),
                                0.5 * (zs[k] + zs[k + 1]));
        const bool in_union = insideUnion(spec, c);
        EXPECT_EQ(in_union, insideModel(model, c)) << "cell centre " << c.transpose();
        if (in_union)
          union_volume += (xs[i + 1] - xs[i]) * (ys[j + 1] - ys[j]) * (zs[k + 1] - zs[k]);
        ++cells;
      }
    }
  }
  EXPECT_GT(cells, 0);
  // Closed and consistently oriented: every directed edge appears reversed in exactly one face.
  std::map<std::array<long, 6>, int> edges;
  const auto key = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    std::array<long, 6> k;
    for (int i = 0; i < 3; ++i) {
      k[i] = std::lround(a[i] * 1e6);
      k[i + 3] = std::lround(b[i] * 1e6);
    }
    return k;
  };
  double volume = 0.0;
  for (const auto& face : model.faces) {
    const auto& v = face.vertices;
    for (std::size_t i = 0; i < v.size(); ++i) ++edges[key(v[i], v[(i + 1) % v.size()])];
    for (std::size_t i = 1; i + 1 < v.size(); ++i) volume += v[0].dot(v[i].cross(v[i + 1])) / 6.0;
  }
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    const std::array<long, 6> reversed = {edge[3], edge[4], edge[5], edge[0], edge[1], edge[2]};
    EXPECT_EQ(edges.count(reversed), 1u);
  }
  // Counter-clockwise from outside gives a positive volume, equal to the boxes' union.
  EXPECT_NEAR(volume, union_volume, 1e-12);
  EXPECT_GT(volume, 0.0);
}

TEST_P(ModelPerClass, InitPointsLieOnTheModelAreSpreadAndLabelled) {
  const auto model = ObjectModel::load(kModels, GetParam());
  ASSERT_GE(model.init_points.size(), 4u);
  for (std::size_t i = 0; i < model.init_points.size(); ++i) {
    const auto& p = model.init_points[i].p_O;
    bool on_surface = false;
    for (const auto& face : model.faces) {
      on_surface = on_surface || (std::abs(face.normal_O.dot(p - face.vertices[0])) < 1e-9 &&
                                  (insideFace(face, p) || [&] {
                                    for (const auto& v : face.vertices) {
                                      if ((v - p).norm() < 1e-9) return true;
                                    }
                                    return false;
                                  }()));
    }
    EXPECT_TRUE(on_surface) << "init point " << i + 1;
    EXPECT_FALSE(model.init_points[i].label.empty());
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GT((model.init_points[j].p_O - p).norm(), 0.03) << i + 1 << " vs " << j + 1;
    }
  }
  // Not all coplanar where the part is not a plate: the smallest singular value of the centred
  // points is well above zero.
  Eigen::MatrixXd centred(3, model.init_points.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& ip : model.init_points) mean += ip.p_O;
  mean /= static_cast<double>(model.init_points.size());
  for (std::size_t i = 0; i < model.init_points.size(); ++i) {
    centred.col(static_cast<Eigen::Index>(i)) = model.init_points[i].p_O - mean;
  }
  const double smallest = Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues()(2);
  const bool plate =
      GetParam() == sim::PartClass::kCoverPlateA || GetParam() == sim::PartClass::kCoverPlateB;
  if (plate) {
    EXPECT_LT(smallest, 1e-9);
  } else {
    EXPECT_GT(smallest, 0.01);
  }
  const cv::Mat picture = cv::imread(model.picture_path);
  EXPECT_FALSE(picture.empty()) << model.picture_path;
}

TEST_P(ModelPerClass, SymmetriesMatchTheGeometry) {
  const auto model = ObjectModel::load(kModels, GetParam());
  ASSERT_FALSE(model.symmetries.empty());
  EXPECT_TRUE(model.symmetries[0].isApprox(Eigen::Isometry3d::Identity()));
  // Plates and the module have a half-turn symmetry; the bracket (leg on one side) has none.
  EXPECT_EQ(model.symmetries.size(), GetParam() == sim::PartClass::kLBracket ? 1u : 2u);
}

INSTANTIATE_TEST_SUITE_P(AllClasses, ModelPerClass, ::testing::ValuesIn(sim::kAllPartClasses),
                         [](const auto& info) { return std::string(sim::toString(info.param)); });

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(ModelFilesTest, MalformedFilesNameTheFileAndLine) {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<ModelFace> faces;
  const std::string cao = writeTemp("bad.cao", "V1\n# points\n3\n0 0 0\n1 0 x\n0 1 0\n");
  try {
    parseCaoFile(cao, vertices, faces);
    FAIL() << "no error";
  } catch (const PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.cao:5: expected coordinate of 3D point 1"),
              std::string::npos)
        << e.what();
  }
  const std::string index =
      writeTemp("index.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 7\n0\n0\n");
  EXPECT_THROW(parseCaoFile(index, vertices, faces), PerceptionError);
  const std::string init = writeTemp("bad.init", "4\n0 0 0\n1 0 0\n0 1\n");
  try {
    parseInitFile(init);
    FAIL() << "no error";
  } catch (const PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.init:4: expected 'x y z' of init point 3"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ObjectModel::load("/nonexistent", sim::PartClass::kLBracket), PerceptionError);
  const auto labelled = parseInitFile(writeTemp("ok.init",
                                                "# c\n4\n0 0 0 # a corner\n1 0 0\n"
                                                "0 1 0\n1 1 0  # last\n"));
  ASSERT_EQ(labelled.size(), 4u);
  EXPECT_EQ(labelled[0].label, "a corner");
  EXPECT_EQ(labelled[1].label, "point 2");
  EXPECT_EQ(labelled[3].label, "last");
}

}  // namespace
}  // namespace evb::perception
