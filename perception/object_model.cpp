// Loading of the .cao / .init model assets of a part class (no ViSP here: the operator page and the
// simulated operator need the init points without pulling in the tracker).
#include "perception/object_model.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "perception/perception_error.h"

namespace evb::perception {
namespace {

struct Token {
  std::string text;
  int line = 0;
};

// Splits a file into whitespace-separated tokens, dropping '#' comments, keeping line numbers.
std::vector<Token> tokenize(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PerceptionError(path + ": cannot open the model file");
  std::vector<Token> tokens;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string word;
    while (words >> word) tokens.push_back({word, line_number});
  }
  return tokens;
}

class TokenReader {
 public:
  TokenReader(std::string path, std::vector<Token> tokens)
      : path_(std::move(path)), tokens_(std::move(tokens)) {}

  [[noreturn]] void fail(const std::string& expected) const {
    const int line =
        pos_ < tokens_.size() ? tokens_[pos_].line : (tokens_.empty() ? 0 : tokens_.back().line);
    const std::string found =
        pos_ < tokens_.size() ? "'" + tokens_[pos_].text + "'" : "end of file";
    throw PerceptionError(path_ + ":" + std::to_string(line) + ": expected " + expected +
                          ", found " + found);
  }
  const std::string& next(const std::string& expected) {
    if (pos_ >= tokens_.size()) fail(expected);
    return tokens_[pos_++].text;
  }
  double number(const std::string& expected) {
    const std::string& text = next(expected);
    try {
      std::size_t used = 0;
      const double value = std::stod(text, &used);
      if (used == text.size() && std::isfinite(value)) return value;
    } catch (const std::exception&) {
    }
    --pos_;
    fail(expected);
  }
  int count(const std::string& expected, int max_value) {
    const double value = number(expected);
    if (value < 0 || value > max_value || value != std::floor(value)) {
      --pos_;
      fail(expected);
    }
    return static_cast<int>(value);
  }
  bool done() const { return pos_ >= tokens_.size(); }

 private:
  std::string path_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
};

Eigen::Vector3d faceNormal(const std::vector<Eigen::Vector3d>& vertices) {
  // Newell's method: robust for non-convex planar polygons (the bracket's L-shaped end caps).
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector3d& a = vertices[i];
    const Eigen::Vector3d& b = vertices[(i + 1) % vertices.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
  }
  return n;
}

}  // namespace

void parseCaoFile(const std::string& path, std::vector<Eigen::Vector3d>& vertices,
                  std::vector<ModelFace>& faces) {
  TokenReader reader(path, tokenize(path));
  if (reader.next("the header V1") != "V1") {
    throw PerceptionError(path + ":1: expected the header V1");
  }
  vertices.clear();
  faces.clear();
  const int n_points = reader.count("the number of 3D points", 100000);
  for (int i = 0; i < n_points; ++i) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = reader.number("coordinate of 3D point " + std::to_string(i));
    vertices.push_back(p);
  }
  if (reader.count("the number of 3D lines (0: we write faces from points)", 0) != 0) {
    reader.fail("0 lines");
  }
  reader.count("the number of faces from lines (0)", 0);
  const int n_faces = reader.count("the number of faces from points", 100000);
  for (int f = 0; f < n_faces; ++f) {
    const std::string what = "face " + std::to_string(f);
    const int n = reader.count("the vertex count of " + what + " (>= 3)", n_points);
    if (n < 3) reader.fail("at least 3 vertices in " + what);
    ModelFace face;
    for (int k = 0; k < n; ++k) {
      const int index = reader.count(
          "a vertex index of " + what + " below " + std::to_string(n_points), n_points - 1);
      face.vertices.push_back(vertices[static_cast<std::size_t>(index)]);
    }
    const Eigen::Vector3d n_raw = faceNormal(face.vertices);
    if (n_raw.norm() < 1e-12) reader.fail("a non-degenerate " + what);
    face.normal_O = n_raw.normalized();
    faces.push_back(std::move(face));
  }
  reader.count("the number of cylinders (0)", 0);
  reader.count("the number of circles (0)", 0);
  if (!reader.done()) reader.fail("end of file");
}

std::vector<InitPoint> parseInitFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PerceptionError(path + ": cannot open the init file");
  std::vector<InitPoint> points;
  std::string line;
  int line_number = 0;
  int expected = -1;
  while (std::getline(in, line)) {
    ++line_number;
    std::string label;
    if (const auto hash = line.find('#'); hash != std::string::npos) {
      label = line.substr(hash + 1);
      line.resize(hash);
      const auto first = label.find_first_not_of(" \t");
      const auto last = label.find_last_not_of(" \t\r");
      label = first == std::string::npos ? "" : label.substr(first, last - first + 1);
    }
    std::istringstream words(line);
    std::vector<double> values;
    std::string word;
    while (words >> word) {
      try {
        std::size_t used = 0;
        values.push_back(std::stod(word, &used));
        if (used != word.size() || !std::isfinite(values.back())) throw std::invalid_argument(word);
      } catch (const std::exception&) {
        throw PerceptionError(path + ":" + std::to_string(line_number) +
                              ": expected a number, found '" + word + "'");
      }
    }
    if (values.empty()) continue;
    if (expected < 0) {
      if (values.size() != 1 || values[0] < 4 || values[0] != std::floor(values[0])) {
        throw PerceptionError(path + ":" + std::to_string(line_number) +
                              ": expected the number of init points (an integer >= 4)");
      }
      expected = static_cast<int>(values[0]);
      continue;
    }
    if (values.size() != 3) {
      throw PerceptionError(path + ":" + std::to_string(line_number) +
                            ": expected 'x y z' of init point " +
                            std::to_string(points.size() + 1));
    }
    if (static_cast<int>(points.size()) == expected) {
      throw PerceptionError(path + ":" + std::to_string(line_number) + ": more than the " +
                            std::to_string(expected) + " init points announced");
    }
    points.push_back({Eigen::Vector3d(values[0], values[1], values[2]),
                      label.empty() ? "point " + std::to_string(points.size() + 1) : label});
  }
  if (expected < 0) throw PerceptionError(path + ": expected the number of init points");
  if (static_cast<int>(points.size()) != expected) {
    throw PerceptionError(path + ": expected " + std::to_string(expected) + " init points, found " +
                          std::to_string(points.size()));
  }
  return points;
}

std::string defaultModelsDir(const std::string& source_root) {
  return source_root + "/assets/models";
}

ImagePoint project(const sim::CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_C) {
  return {intrinsics.fx * p_C.x() / p_C.z() + intrinsics.cx,
          intrinsics.fy * p_C.y() / p_C.z() + intrinsics.cy};
}

ObjectModel ObjectModel::load(const std::string& models_dir, sim::PartClass part_class) {
  ObjectModel model;
  model.part_class = part_class;
  const std::string stem = models_dir + "/" + std::string(sim::toString(part_class));
  model.cao_path = stem + ".cao";
  model.init_path = stem + ".init";
  model.picture_path = stem + ".png";
  parseCaoFile(model.cao_path, model.vertices_O, model.faces);
  if (model.vertices_O.empty()) throw PerceptionError(model.cao_path + ": the model has no points");
  model.init_points = parseInitFile(model.init_path);
  model.bbox_min_O = model.bbox_max_O = model.vertices_O.front();
  for (const auto& p : model.vertices_O) {
    model.bbox_min_O = model.bbox_min_O.cwiseMin(p);
    model.bbox_max_O = model.bbox_max_O.cwiseMax(p);
  }
  model.symmetries.push_back(Eigen::Isometry3d::Identity());
  // A half turn about z of O through the bounding box centre, if it maps every vertex onto one.
  const Eigen::Vector3d centre = 0.5 * (model.bbox_min_O + model.bbox_max_O);
  Eigen::Isometry3d half_turn = Eigen::Isometry3d::Identity();
  half_turn.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  half_turn.translation() = centre - half_turn.linear() * centre;
  half_turn.translation().z() = 0.0;
  bool symmetric = true;
  for (const auto& p : model.vertices_O) {
    const Eigen::Vector3d q = half_turn * p;
    bool found = false;
    for (const auto& r : model.vertices_O) found = found || (q - r).norm() < 1e-6;
    symmetric = symmetric && found;
  }
  if (symmetric) model.symmetries.push_back(half_turn);
  return model;
}

}  // namespace evb::perception
