// What the page's 3D view and plots are fed: the arm's joints, its planned tool path and the
// operator's wait in the state JSON; the static scene in 3D for every scenario; the page's
// libraries served from web/node_modules (and a clear error naming scripts/setup without them).
#include <cmath>
#include <fstream>
#include <set>

#include "server/api/api.h"
#include "sim/part_catalog.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"
#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

namespace fs = std::filesystem;

TEST(SceneView, StateJsonCarriesTheArmJointsToolPathAndOperatorWait) {
  RunSnapshot snapshot;
  snapshot.arm_joints = {{"iiwa_joint_1", 0.12345678}, {"iiwa_joint_2", -1.5}};
  snapshot.arm_path_B = {{0.3634, -0.1841, 1.2}, {0.5, 0.0, 0.9}};
  snapshot.operator_waiting = true;
  RunSnapshot::Obstacle obstacle;
  obstacle.name = "obstacle_1";
  obstacle.shape = "cylinder";
  obstacle.size_x_m = obstacle.size_y_m = 0.5;
  obstacle.size_z_m = 1.8;
  snapshot.obstacles.push_back(obstacle);
  const json state = stateJson(snapshot);

  ASSERT_TRUE(state["arm_joints"].is_object());
  EXPECT_EQ(state["arm_joints"].size(), 2u);
  // Rounded to 0.1 mrad: 0.1 mm at a metre's reach, far below what the view shows.
  EXPECT_DOUBLE_EQ(state["arm_joints"]["iiwa_joint_1"].get<double>(), 0.1235);
  EXPECT_DOUBLE_EQ(state["arm_joints"]["iiwa_joint_2"].get<double>(), -1.5);
  ASSERT_EQ(state["arm_path_B"].size(), 2u);
  EXPECT_EQ(state["arm_path_B"][0], json({0.363, -0.184, 1.2}));
  EXPECT_EQ(state["operator_waiting"], true);
  EXPECT_DOUBLE_EQ(state["obstacles"][0]["size_z_m"].get<double>(), 1.8);

  // A run with nothing planned still has the fields, empty.
  const json idle = stateJson(RunSnapshot{});
  EXPECT_TRUE(idle["arm_joints"].is_object() && idle["arm_joints"].empty());
  EXPECT_TRUE(idle["arm_path_B"].is_array() && idle["arm_path_B"].empty());
  EXPECT_EQ(idle["operator_waiting"], false);
}

TEST(SceneView, EachScenarioHasItsStaticBodiesAndPartClassesIn3d) {
  ResultsStore store(":memory:");
  RunManager manager(RunManager::Options{sourceRoot()}, store);
  ApiContext context(manager, sourceRoot());
  for (const std::string& name : scenarioNames(sourceRoot())) {
    const sim::Scenario scenario =
        sim::loadScenario(sim::scenarioPath(name, sourceRoot()), sourceRoot() + "/assets");
    const json& scene = sceneView(context, name)->scene3d;
    std::map<std::string, json> bodies;
    for (const json& body : scene["bodies"]) bodies[body["name"]] = body;
    for (const char* fixed : {"floor", "walls", "table", "tray"}) {
      EXPECT_TRUE(bodies.contains(fixed)) << name << ": " << fixed;
    }
    for (const sim::StaticBodySpec& spec : scenario.static_bodies) {
      ASSERT_TRUE(bodies.contains(spec.name)) << name << ": " << spec.name;
      ASSERT_EQ(bodies[spec.name]["shapes"].size(), spec.boxes.size()) << spec.name;
      // A KR500's first box: its full size, at its centre, in W.
      const json& box = bodies[spec.name]["shapes"][0];
      EXPECT_EQ(box["kind"], "box");
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(box["size_m"][i].get<double>(), spec.boxes[0].size_m[i], 1e-3) << spec.name;
        EXPECT_NEAR(box["X_BS"]["p"][i].get<double>(), spec.boxes[0].center_m[i], 1e-3);
      }
    }
    for (const sim::BinSpec& bin : scenario.bins) {
      ASSERT_TRUE(bodies.contains(bin.id)) << name << ": " << bin.id;
      const json& X_WB = bodies[bin.id]["X_WB"];
      EXPECT_NEAR(X_WB["p"][0].get<double>(), bin.pose.x, 1e-3) << bin.id;
      EXPECT_NEAR(X_WB["p"][1].get<double>(), bin.pose.y, 1e-3) << bin.id;
      // The walls reach the bin's rim: the highest shape top is its height.
      double top = 0.0;
      for (const json& shape : bodies[bin.id]["shapes"]) {
        top = std::max(top,
                       shape["X_BS"]["p"][2].get<double>() + shape["size_m"][2].get<double>() / 2);
      }
      EXPECT_NEAR(top, bin.size_m.z(), 1e-3) << bin.id;
    }
    const sim::PartCatalog catalog = sim::PartCatalog::load(scenario.catalog_file);
    for (sim::PartClass part_class : sim::kAllPartClasses) {
      const std::string class_name(sim::toString(part_class));
      const json& shapes = scene["part_classes"][class_name]["shapes"];
      ASSERT_EQ(shapes.size(), catalog.at(part_class).boxes.size()) << class_name;
    }
    EXPECT_NEAR(scene["start_pose"]["x"].get<double>(), scenario.start_pose.x, 1e-3);
  }
}

TEST(SceneView, TheSceneEndpointNamesTheUrdfThePageLoads) {
  TestServer server;
  httplib::Client client = server.client();
  // The robot figures the scene endpoint adds: the URDF's URL, served without a token like the
  // page's files, and the joints the state names.
  ResultsStore store(":memory:");
  RunManager manager(RunManager::Options{sourceRoot()}, store);
  ApiContext context(manager, sourceRoot());
  const std::string urdf_url = context.robot["urdf_url"];
  EXPECT_EQ(urdf_url, "/robot/kmr_iiwa.urdf");
  const sim::RobotModel robot = sim::RobotModel::load(sourceRoot() + "/assets/robot/kmr_iiwa.json");
  EXPECT_EQ(context.robot["arm_joints"].get<std::vector<std::string>>(), robot.armJoints());
  httplib::Result urdf = client.Get(urdf_url);
  ASSERT_TRUE(urdf);
  EXPECT_EQ(urdf->status, 200);
  EXPECT_EQ(urdf->get_header_value("Content-Type"), "application/xml");
  EXPECT_NE(urdf->body.find("<robot name=\"kmr_iiwa\""), std::string::npos);
  // Only robot files: not the JSON beside it, nothing outside assets/robot.
  for (const char* path : {"/robot/kmr_iiwa.json", "/robot/../scenarios/mini.json",
                           "/robot/%2e%2e/scenarios/mini.json", "/robot/nothing.urdf"}) {
    httplib::Result refused = client.Get(path);
    ASSERT_TRUE(refused) << path;
    EXPECT_TRUE(refused->status == 400 || refused->status == 404) << path << " " << refused->status;
    EXPECT_EQ(refused->body.find("\"parts\""), std::string::npos) << path;
  }
  httplib::Result unknown = client.Get("/api/runs/999/scene");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  EXPECT_EQ(errorOf(unknown)["code"], "unknown_run");
}

TEST(SceneView, ThePagesLibrariesComeFromWebNodeModules) {
  const fs::path modules = fs::path(sourceRoot()) / "web" / "node_modules";
  if (!fs::is_regular_file(modules / "three" / "package.json")) {
    GTEST_SKIP() << "web/node_modules is not installed (scripts/setup installs it)";
  }
  TestServer server;
  httplib::Client client = server.client();
  struct Served {
    const char* url;
    const char* file;  // under web/node_modules
    const char* type;
  };
  for (const Served& served :
       {Served{"/vendor/three/build/three.module.js", "three/build/three.module.js",
               "text/javascript; charset=utf-8"},
        Served{"/vendor/three/examples/jsm/controls/OrbitControls.js",
               "three/examples/jsm/controls/OrbitControls.js", "text/javascript; charset=utf-8"},
        Served{"/vendor/urdf-loader/src/URDFLoader.js", "urdf-loader/src/URDFLoader.js",
               "text/javascript; charset=utf-8"},
        Served{"/vendor/uplot/dist/uPlot.esm.js", "uplot/dist/uPlot.esm.js",
               "text/javascript; charset=utf-8"},
        Served{"/vendor/uplot/dist/uPlot.min.css", "uplot/dist/uPlot.min.css",
               "text/css; charset=utf-8"}}) {
    httplib::Result answer = client.Get(served.url);
    ASSERT_TRUE(answer) << served.url;
    ASSERT_EQ(answer->status, 200) << served.url << ": " << answer->body.substr(0, 200);
    EXPECT_EQ(answer->get_header_value("Content-Type"), served.type) << served.url;
    std::ifstream in(modules / served.file, std::ios::binary);
    const std::string on_disk((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    EXPECT_EQ(answer->body.size(), on_disk.size()) << served.url;
    EXPECT_TRUE(answer->body == on_disk) << served.url;
    // The browser's copy stays valid while the file does not change.
    const std::string etag = answer->get_header_value("ETag");
    ASSERT_FALSE(etag.empty()) << served.url;
    httplib::Result again = client.Get(served.url, {{"If-None-Match", etag}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304) << served.url;
    EXPECT_TRUE(again->body.empty());
  }
  // Nothing but the folders the page imports from, of the packages it uses.
  for (const char* path : {"/vendor/three/package.json", "/vendor/three/src/Three.js",
                           "/vendor/left-pad/index.js", "/vendor/three/build/../package.json",
                           "/vendor/three/build/%2e%2e/package.json", "/vendor/uplot/dist/"}) {
    httplib::Result refused = client.Get(path);
    ASSERT_TRUE(refused) << path;
    EXPECT_TRUE(refused->status == 400 || refused->status == 404) << path << " " << refused->status;
    EXPECT_EQ(refused->body.find("\"version\""), std::string::npos) << path;
  }
}

TEST(SceneView, WithoutTheInstalledLibrariesTheAnswerSaysToRunSetup) {
  // A source root with the page but no web/node_modules, as a clone before scripts/setup.
  const fs::path root =
      fs::path(::testing::TempDir()) / ("evb_no_modules_" + std::to_string(getpid()));
  fs::create_directories(root / "web");
  std::ofstream(root / "web" / "index.html") << "<html></html>";
  {
    ResultsStore store(":memory:");
    RunManager::Options options;
    options.source_root = root.string();
    RunManager manager(options, store);
    HttpServerOptions server_options;
    server_options.port = 0;
    server_options.source_root = root.string();
    HttpServer http(server_options, manager);
    httplib::Client client("127.0.0.1", http.start());
    httplib::Result missing = client.Get("/vendor/three/build/three.module.js");
    ASSERT_TRUE(missing);
    EXPECT_EQ(missing->status, 500);
    const json error = errorOf(missing);
    EXPECT_EQ(error["code"], "not_installed");
    EXPECT_NE(error["message"].get<std::string>().find("scripts/setup"), std::string::npos)
        << error["message"];
    // The page itself is still there.
    httplib::Result page = client.Get("/");
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 200);
    http.stop();
    manager.shutdown();
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace evb::server::testing
