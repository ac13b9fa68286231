// What the robot knows of the tray from its own depth images: a height map of the tray floor and
// the blobs standing on it. It lets the robot ask the operator only where a part of the class may
// lie, and go first to the view point that shows one (the operator still identifies the part).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "perception/object_model.h"
#include "sim/types.h"

namespace evb::perception {

/// The tray floor as the scenario gives it: the axis-aligned rectangle inside the walls, in the
/// world plane, at the floor's height.
struct TrayFloor {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d inner_size_m = Eigen::Vector2d::Zero();
  double floor_z_m = 0.0;
};

/// A connected region of the map higher than the floor: one part, several touching parts, or a
/// part seen only in part.
struct TrayBlob {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // of its minimum-area rectangle
  double length_m = 0.0;                               // the rectangle's long side
  double width_m = 0.0;
  double yaw_rad = 0.0;       // of the long side, in the world plane
  double top_height_m = 0.0;  // highest cell above the floor
  /// The largest the blob may be: its rectangle grown over the never-observed cells next to it
  /// (a tall part's shadow, the image's edge); infinity when those reach farther than
  /// TrayMapConfig::max_hidden_extent_m.
  double max_length_m = 0.0;
  double max_width_m = 0.0;
  bool complete = false;  // every cell around it was seen as floor: its extent is known
  /// Several blobs that only never-observed cells separate (a bracket's leg cut from its base by
  /// the leg's own shadow, touching parts in each other's shadow), taken as one; each of them is
  /// also a blob of its own.
  bool joined = false;
  std::vector<Eigen::Vector2d> corners_W;  // the rectangle's four corners
  std::vector<float> cell_heights_m;       // of its cells, ascending
  double cell_area_m2 = 0.0;

  /// The area of its cells whose height above the floor lies in [low_m, high_m].
  double areaBetween(double low_m, double high_m) const;
};

struct TrayMapConfig {
  double cell_m = 0.005;
  double occupied_height_m = 0.0015;  // half a cover plate's thickness; floor noise is ~0.2 mm
  double wall_margin_m = 0.01;        // cells this close to the walls are not mapped
  int min_blob_cells = 12;            // smaller regions are noise or a part's sliver
  double max_hidden_extent_m = 0.08;  // unobserved cells beyond this leave a blob unbounded
  /// The camera's depth noise, sigma = coeff * z^2 (its data sheet's figure). A cell higher than
  /// occupied_height_m reads at least its highest pixel less this many sigmas: a thin wall's top
  /// is a few of the pixels a side view puts in its cell, and their mean reads it half as tall.
  double depth_noise_coeff = 0.001;
  double top_noise_sigmas = 3.0;
};

class TrayMap {
 public:
  explicit TrayMap(TrayFloor floor, TrayMapConfig config = {});

  /// Adds a depth image (z along the optical axis, 0 = invalid) taken from the camera pose X_WC,
  /// the robot's estimate. Every cell the image sees takes the mean height of its pixels (where
  /// that is above the occupied height, its highest pixel less the noise allowance if higher);
  /// cells it does not see keep what was known.
  void integrate(const std::vector<float>& depth_m, const sim::CameraIntrinsics& intrinsics,
                 const Eigen::Isometry3d& X_WC);

  /// A part the robot took away: the cells under its bounding box (grown by margin_m) become
  /// floor until they are seen again.
  void clearPart(const Eigen::Isometry3d& X_WO, const ObjectModel& model, double margin_m);

  /// The blobs of the map, largest first: its connected regions, and each group of regions that
  /// reach each other through never-observed cells only (TrayBlob::joined).
  std::vector<TrayBlob> blobs() const;

  /// How much never-observed floor the camera at X_WC would see (within the image shrunk by
  /// margin_px), in m^2, sampled on a 2 cm grid of the floor.
  double unobservedAreaInView(const Eigen::Isometry3d& X_WC,
                              const sim::CameraIntrinsics& intrinsics, double margin_px) const;

  /// The height above the floor the map knows at p_W: nothing where it never saw the floor or
  /// outside the mapped floor.
  std::optional<double> heightAt(const Eigen::Vector2d& p_W) const;

  /// Per cell (row-major, rows along +y), the connected region of cells higher than the occupied
  /// height it belongs to (4-connected, as blobs() joins them), 0 for the others.
  std::vector<int> regionLabels() const;
  /// The cell at p_W, an index into regionLabels(): -1 outside the mapped floor.
  int cellIndex(const Eigen::Vector2d& p_W) const { return index(p_W); }

  double observedFraction() const;
  const TrayFloor& floor() const { return floor_; }
  double cellSize() const { return config_.cell_m; }
  int columns() const { return columns_; }
  int rows() const { return rows_; }

 private:
  int index(const Eigen::Vector2d& p_W) const;  // -1 outside the mapped floor
  // The regions of occupied cells, per cell (0: none); returns their count plus one.
  int label(std::vector<int>& labels) const;
  Eigen::Vector2d cellCenter(int column, int row) const;

  TrayFloor floor_;
  TrayMapConfig config_;
  Eigen::Vector2d origin_W_ = Eigen::Vector2d::Zero();  // lower-left corner of cell (0, 0)
  int columns_ = 0;
  int rows_ = 0;
  std::vector<float> height_m_;  // per cell (row-major, rows along +y), above the floor
  std::vector<std::uint8_t> observed_;
};

/// Whether a blob may be, or hold, a part of the model's class. Sizes are the model's bounding
/// box (x, y in the plane, z up). A blob lower than 3/4 of the part's height cannot be it, nor
/// one whose largest possible size is smaller than the part. A part with a broad flat top (more
/// than 100 cm^2) needs a third of that top seen at its height. A blob whose seen and largest
/// sizes both match exactly one of `others`, but not `model`, is that other part.
bool blobMayHold(const TrayBlob& blob, const ObjectModel& model,
                 const std::vector<const ObjectModel*>& others);

/// Whether the blob's rectangle projects inside the image of a camera at X_WC shrunk by
/// margin_px (all corners in front of it), at the heights above the floor low_m and high_m (at
/// most its top): those of the init points the operator must see.
bool blobInView(const TrayBlob& blob, double floor_z_m, const Eigen::Isometry3d& X_WC,
                const sim::CameraIntrinsics& intrinsics, double margin_px, double low_m = 0.0,
                double high_m = std::numeric_limits<double>::infinity());

/// The heights of the model's init points above its bottom: {lowest, highest}.
std::pair<double, double> initPointHeights(const ObjectModel& model);

}  // namespace evb::perception
