// The robot initialises its own tracker: pose hypotheses for a part of a class from the tray's
// height map (its blobs' rectangles, the CAD model's size and height signature), each tried
// through the tracker and judged by the same quality gate that judges an operator's clicks.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "perception/tracker.h"
#include "perception/tray_map.h"
#include "sim/types.h"

namespace evb::perception {

/// One pose a part of the class may have on the tray floor.
struct PoseHypothesis {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  /// Share (weighted by height) of the model's footprint samples the map saw at the model's
  /// height there; only samples the map observed count.
  double map_agreement = 0.0;
  double observed_share = 0.0;  // of the footprint samples, those the map observed
  int continued_sides = 0;      // sides beyond which the map shows something standing
};

struct SelfInitConfig {
  // A footprint sample agrees when the map's height h lies in
  // [low_share * e, high_share * e + high_margin_m] of the model's height e there: cells mix
  // part and floor at edges, and a side face seen obliquely reads as partial heights.
  double low_share = 0.5;
  double high_share = 1.3;
  double high_margin_m = 0.004;
  double footprint_step_m = 0.005;  // the map's cell
  double min_observed_share = 0.6;  // a part the map saw less of is tried from another view
  double min_map_agreement = 0.75;
  // The part ends where the model ends: along each side of the footprint, this far outside it,
  // the map must not show something standing on the floor on more than `continued_share` of the
  // observed samples. In a blob of bounded extent one such side is a touching neighbour; two or
  // more are a bigger part (a plate B's outline inside a plate A's). In a blob cut by the
  // image's edge none may be.
  double ring_offset_m = 0.012;
  double continued_share = 0.6;
  int max_continued_sides = 1;
  // Hypotheses tried through the tracker per request (each ~10 ms); after one passes the gate,
  // only those nearly as well supported by the map (an ambiguity) are tried as well.
  int max_tracked = 4;
  double ambiguity_margin = 0.02;
  double image_margin_px = 4.0;  // every init point this far inside the image
  // Hypotheses closer than these to a kept one (over the model's symmetries) are the same.
  // (the tracker converges from this far: its moving edges search 8 px).
  double same_translation_m = 0.012;
  double same_rotation_rad = 5.0 * M_PI / 180.0;
  // A tracked pose must lie flat on the floor, as every part on the tray does.
  double max_tilt_rad = 3.0 * M_PI / 180.0;
  double max_floor_offset_m = 0.005;
  // Along every face edge with a depth step the camera sees, at least this share of the points
  // 1.5-4.5 mm inside it must agree with the depth image (Tracker::edgeDepthAgreement): the
  // tracker can settle with every moving edge valid on a neighbour's or a shadow's parallel edge,
  // 5-7 mm off, where the whole-surface depth check still agrees.
  double min_edge_depth_share = 0.3;
  // Before tracking, what the map shows standing apart from the hypothesis's own region, farther
  // than this from its footprint, is painted over in the floor's colour in the image the tracker
  // sees: a neighbour's edges 1-2 cm away lie within the moving edges' search and pull the
  // tracker onto them. The margin covers a hypothesis's error (the rectangle's 5 mm cells). The
  // gate's depth checks still see the whole depth image.
  double clutter_margin_m = 0.008;
  // Cells of the map higher than this are something standing (the map's occupied height).
  double standing_m = 0.0015;
  // A hypothesis centred this close to a part set aside (given up before) is that part again.
  double set_aside_radius_m = 0.05;
};

/// Whether the floor position p_W is one of the positions `set_aside` (within radius_m of it).
bool isSetAside(const std::vector<Eigen::Vector2d>& set_aside, const Eigen::Vector2d& p_W,
                double radius_m);

/// What one self-initialisation request gave.
struct SelfInitResult {
  bool accepted = false;
  TrackResult track;  // the accepted one, else the best rejected (verdict says which)
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // accepted: from the camera estimate
  int hypotheses = 0;                                      // supported by the map
  int tracked = 0;                                         // tried through the tracker
  EdgeDepthAgreement edge_depth;                           // of `track`'s pose
  std::string reason;                                      // why nothing was accepted
  /// The hypotheses left untried because an init point lay outside the image: another view may
  /// show them whole.
  std::vector<Eigen::Isometry3d> cut_by_edge;
  double elapsed_ms = 0.0;
  double cpu_ms = 0.0;
};

/// Guarantees: reads only the frame, the robot's camera pose estimate and its own tray map; an
/// accepted pose passed every check of the tracker's QualityGate. Not thread-safe (its tracker
/// is not).
class SelfInitializer {
 public:
  explicit SelfInitializer(Tracker& tracker, SelfInitConfig config = {});

  /// Hypotheses for a part of the class from the map's blobs, best supported first. A blob that
  /// may hold the class (blobMayHold) gives the pose centred on its rectangle when its size is
  /// the model's, and the poses with a model corner on each rectangle corner (touching parts
  /// that merged into one blob, a part seen only in part), each turned by a half turn unless the
  /// model is symmetric under it (the bracket's leg side).
  std::vector<PoseHypothesis> hypotheses(const TrayMap& map, sim::PartClass part_class) const;

  /// Tries the hypotheses whose init points all lie in the frame, through the tracker, except
  /// those at the floor positions `set_aside` (parts of the class the robot gave up: found again,
  /// such a part would take every later search of its class).
  SelfInitResult initialise(const sim::RgbdFrame& frame, const Eigen::Isometry3d& X_WC_estimate,
                            const TrayMap& map, sim::PartClass part_class,
                            const std::vector<Eigen::Vector2d>& set_aside = {});

  const SelfInitConfig& config() const { return config_; }

 private:
  struct FootprintSample {
    Eigen::Vector2d p_O;
    double height_m;  // of the model's top there
  };
  double support(const TrayMap& map, const std::vector<FootprintSample>& samples,
                 const Eigen::Isometry3d& X_WO, double* observed_share) const;
  void lieFlat(TrackResult& track, const Eigen::Isometry3d& X_WC, double floor_z_m) const;
  int continuedSides(const TrayMap& map, sim::PartClass part_class,
                     const Eigen::Isometry3d& X_WO) const;
  // Paints into scratch_ (a copy of frame), in the colour of the floor around it, what the map
  // shows standing beyond the hypothesis's footprint grown by clutter_margin_m in regions
  // (TrayMap::regionLabels) other than those under the footprint; returns the painted pixels'
  // indices so that they can be restored.
  std::vector<std::size_t> maskClutter(const sim::RgbdFrame& frame, const Eigen::Isometry3d& X_WC,
                                       const TrayMap& map, const std::vector<int>& regions,
                                       const ObjectModel& model, const Eigen::Isometry3d& X_WO);

  Tracker& tracker_;
  SelfInitConfig config_;
  std::vector<std::vector<FootprintSample>> footprints_;  // per class
  sim::RgbdFrame scratch_;  // the frame the tracker sees, clutter painted over
};

}  // namespace evb::perception
