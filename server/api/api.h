// The REST API's building blocks that need no socket: the error type every handler throws, strict
// request-body parsing, and the JSON views of runs, snapshots, trees and operator requests.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/mission/run.h"
#include "server/store/results_store.h"

namespace httplib {
class Server;
}

namespace evb::server {

class RunManager;

/// An error answered as `{"error":{"code","message","where"}}` with an HTTP status (4xx).
struct ApiError : std::runtime_error {
  ApiError(int status_code, std::string error_code, const std::string& message,
           std::string error_where = "")
      : std::runtime_error(message),
        status(status_code),
        code(std::move(error_code)),
        where(std::move(error_where)) {}
  int status;
  std::string code;   // bad_json, unknown_field, wrong_type, missing_field, invalid_value, ...
  std::string where;  // JSON path of the offending value ("/points/2/u"), or the resource
};

nlohmann::json errorJson(const std::string& code, const std::string& message,
                         const std::string& where);

/// Serialises an answer. Text that came from outside (a path, an id, a body's bytes quoted in a
/// message) may be invalid UTF-8, on which nlohmann's plain dump() throws: here each invalid byte
/// becomes U+FFFD instead. Use it for every JSON the server sends.
std::string dumpJson(const nlohmann::json& value);

/// Parses a request body that must be one JSON object whose keys are all in `allowed`
/// (an empty body counts as `{}` when `empty_is_object`). Throws ApiError 400, or 422
/// `invalid_value` (where: its JSON path) for a number beyond a double's range.
nlohmann::json parseBodyObject(const std::string& body, const std::vector<std::string>& allowed,
                               bool empty_is_object = false);

/// Typed field readers: nullopt when absent; ApiError 400 wrong_type when present with a wrong
/// type.
std::optional<std::string> stringField(const nlohmann::json& object, const std::string& key,
                                       const std::string& where_prefix = "");
std::optional<double> numberField(const nlohmann::json& object, const std::string& key,
                                  const std::string& where_prefix = "");
std::optional<std::uint64_t> unsignedField(const nlohmann::json& object, const std::string& key,
                                           const std::string& where_prefix = "");

/// `POST /api/runs` body -> RunConfig. `scenarios` are the names the server offers; a name not
/// among them is 422. Throws ApiError.
RunConfig parseRunConfig(const std::string& body, const std::vector<std::string>& scenarios,
                         const std::string& source_root);

/// The clicks of `POST .../operator/points`, checked against the image size and the number of
/// labels (422; kAnyPointCount skips that check) and against types and fields (400).
struct OperatorPoints {
  std::uint64_t frame_number = 0;
  std::vector<ImagePoint> points;
};
inline constexpr std::size_t kAnyPointCount = static_cast<std::size_t>(-1);
OperatorPoints parseOperatorPoints(const std::string& body, int image_width, int image_height,
                                   std::size_t expected_points);

/// The scenarios under <source_root>/assets/scenarios: [{"name","description"}], sorted by name.
nlohmann::json listScenarios(const std::string& source_root);
std::vector<std::string> scenarioNames(const std::string& source_root);

nlohmann::json poseJson(const Eigen::Isometry3d& X);
nlohmann::json pose2Json(const sim::Pose2& pose);
/// `GET .../state`: everything the map view draws, plus the run's figures.
nlohmann::json stateJson(const RunSnapshot& snapshot);
/// The published camera frame's number and time, plus its intrinsics and true pose X_WC when the
/// run publishes them (for tests that click from the scene's truth).
nlohmann::json cameraJson(const CameraImage& image);
/// `GET .../tree`: the nodes with parent links, statuses, time and failures (own and subtree).
nlohmann::json treeJson(const RunSnapshot& snapshot);
/// A breakpoint's node {uid, path, name, type}; a hit adds sim_time_s and step.
nlohmann::json breakpointNodeJson(const BreakpointNode& node);
nlohmann::json breakpointHitJson(const BreakpointHit& hit);
/// `GET .../tree/nodes/{uid}`: the node with its ports and blackboard entries.
nlohmann::json nodeDetailsJson(const NodeDetails& details);
/// `GET .../operator` for a pending request (picture as a URL under `picture_url`).
nlohmann::json operatorRequestJson(const OperatorRequest& request, const std::string& run_path);
nlohmann::json trackingOutcomeJson(const TrackingOutcome& outcome, const std::string& run_path);
/// A run's row for `GET /api/runs` and `GET /api/runs/{id}`.
nlohmann::json storedRunJson(const StoredRun& run);

/// Renders an occupancy grid as an 8-bit grey PNG (free white, occupied black, unknown grey),
/// top row = largest y, so it shows the map as seen from above with x right.
std::string occupancyPng(const sim::OccupancyGrid& grid);

/// The figures of `ApiContext::robot` (footprint, camera) from the robot model that
/// <source_root>/assets/robot/ describes (the KMR iiwa's nominal figures when it cannot be read).
nlohmann::json loadRobotFigures(const std::string& source_root);

/// What the map view draws that does not move, for one scenario: the occupancy map the robot
/// navigates on (built like the robot builds it, from the static scene), bins, tray, static bodies.
struct SceneView {
  nlohmann::json info;  // {"map":{resolution_m,width,height,origin},"bins","tray","static_bodies"}
  std::string map_png;
  // For the 3D view: {"scenario","workspace","bodies":[{name,X_WB,shapes}],"part_classes",...}
  nlohmann::json scene3d;
};

/// Counts open event streams against two caps: per client address and in all. A stream holds one
/// server thread for as long as it is open, so without the caps a few clients could hold them all.
class StreamSlots {
 public:
  StreamSlots(int per_client, int total);
  /// A place for one more stream of `client`, given back when the last copy of the handle goes;
  /// null when a cap is reached (`reason` then says which).
  std::shared_ptr<void> acquire(const std::string& client, std::string& reason);

 private:
  struct State {
    std::mutex mutex;
    std::map<std::string, int> open;  // per client address
    int open_total = 0;
  };
  int per_client_;
  int total_;
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

/// What the API handlers share: the runs, where assets/ and web/ are, the robot's static figures,
/// the event streams' places and a flag that ends open event streams when the server stops.
struct ApiContext {
  ApiContext(RunManager& run_manager, std::string root)
      : manager(run_manager), source_root(std::move(root)), robot(loadRobotFigures(source_root)) {}
  RunManager& manager;
  std::string source_root;
  std::shared_ptr<std::atomic<bool>> stopping = std::make_shared<std::atomic<bool>>(false);
  StreamSlots streams{8, 160};  // HttpServer sets them from its options
  nlohmann::json robot;         // {"footprint_m", "camera"} from the robot JSON
  std::mutex scenes_mutex;
  std::map<std::string, std::shared_ptr<const SceneView>> scenes;
};

/// Builds (once per scenario, then cached in `context`) the SceneView of a scenario name.
std::shared_ptr<const SceneView> sceneView(ApiContext& context, const std::string& scenario);

/// Registers every /api route on `server`; `context` must outlive the server.
void registerApiRoutes(httplib::Server& server, ApiContext& context);

}  // namespace evb::server
