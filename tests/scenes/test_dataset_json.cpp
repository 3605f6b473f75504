// occ_infos.json: our dialect round trip, the VAD/OccWorld dialect's conversion to the ego frame,
// and the checks (NaN pose, missing frame, unknown category, wrong sizes, ...).
#include <cmath>
#include <filesystem>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {
using nlohmann::json;

Trajectory straight(double step, double lateral) {
  std::vector<Eigen::Vector2d> off(kFutureSteps, Eigen::Vector2d(step, lateral));
  return Trajectory::from_offsets(off, CoordFrame::Ego);
}

Dataset small_dataset() {
  Dataset ds;
  for (int s = 0; s < 2; ++s) {
    Scene scene;
    scene.name = "scene-000" + std::to_string(s + 1);
    for (int i = 0; i < 3; ++i) {
      Frame f;
      f.token = "tok" + std::to_string(s) + std::to_string(i);
      f.timestamp = 0.5 * i;
      f.ego_to_global.translate(Eigen::Vector3d(100.0 + i, 200.0 - s, 0.5));
      f.ego_to_global.rotate(Eigen::AngleAxisd(0.3 * i + 0.1, Eigen::Vector3d::UnitZ()));
      f.ego_speed = 4.25;
      f.ego_future = straight(2.0, s == 0 ? 0.5 : -0.5);
      f.ego_future.valid[5] = i != 2;
      f.command = command_from_final_offset(f.ego_future.points.back());
      AgentBox a;
      a.track_id = 7;
      a.category = AgentCategory::Pedestrian;
      a.status = AgentStatus::NotStanding;
      a.center_ego = Eigen::Vector3d(5.1234, -3.5, 0.8);
      a.size = Eigen::Vector3d(0.7, 0.6, 1.8);
      a.yaw_ego = 1.234567;
      a.velocity_ego = Eigen::Vector2d(0.5, -0.25);
      a.future = straight(0.25, 0.0);
      for (auto& p : a.future.points) p += a.center_ego.head<2>();
      f.agents.push_back(a);
      AgentBox car = a;
      car.track_id = 8;
      car.category = AgentCategory::ConstructionVehicle;
      car.status = AgentStatus::Parked;
      car.status_derived = s == 0;
      car.future = Trajectory{};
      if (s == 1 && i == 1) {  // a box whose velocity the source did not know
        car.velocity_known = false;
        car.velocity_ego.setZero();
      }
      f.agents.push_back(car);
      if (s == 1) f.ego_speed_source = i == 0 ? EgoSpeedSource::Poses : EgoSpeedSource::CanBus;
      scene.frames.push_back(f);
    }
    ds.scenes.push_back(scene);
  }
  ds.splits["train"] = {"scene-0001"};
  ds.splits["val"] = {"scene-0002"};
  return ds;
}

void write_frames(const std::filesystem::path& root, const Dataset& ds) {
  OccupancyGrid g = OccupancyGrid::empty();
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) write_labels_npz(frame_labels_path(root, s, f), g);
}

TEST(DatasetJson, RoundTrip) {
  test::TempDir dir;
  Dataset ds = small_dataset();
  write_frames(dir.path(), ds);
  write_dataset_info(ds, dir.path());
  Dataset back = read_dataset(dir.path());
  EXPECT_EQ(back.root, dir.path().string());
  ASSERT_EQ(back.scenes.size(), 2u);
  EXPECT_EQ(back.splits, ds.splits);
  ASSERT_EQ(back.split("val").size(), 1u);
  EXPECT_EQ(back.split("val")[0]->name, "scene-0002");
  for (size_t s = 0; s < 2; ++s) {
    ASSERT_EQ(back.scenes[s].frames.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      const Frame& a = ds.scenes[s].frames[i];
      const Frame& b = back.scenes[s].frames[i];
      EXPECT_EQ(a.token, b.token);
      EXPECT_NEAR(a.timestamp, b.timestamp, 1e-9);
      EXPECT_TRUE(a.ego_to_global.isApprox(b.ego_to_global, 1e-12));
      EXPECT_NEAR(a.ego_speed, b.ego_speed, 1e-4);
      EXPECT_EQ(a.ego_speed_source, b.ego_speed_source);
      EXPECT_EQ(a.command, b.command);
      ASSERT_EQ(b.ego_future.points.size(), 6u);
      EXPECT_EQ(a.ego_future.valid, b.ego_future.valid);
      for (int t = 0; t < 6; ++t)
        EXPECT_LT((a.ego_future.points[size_t(t)] - b.ego_future.points[size_t(t)]).norm(), 1e-4);
      ASSERT_EQ(b.agents.size(), 2u);
      const AgentBox& pa = a.agents[0];
      const AgentBox& pb = b.agents[0];
      EXPECT_EQ(pa.track_id, pb.track_id);
      EXPECT_EQ(pa.category, pb.category);
      EXPECT_EQ(pa.status, pb.status);
      EXPECT_LT((pa.center_ego - pb.center_ego).norm(), 1e-4);
      EXPECT_LT((pa.size - pb.size).norm(), 1e-4);
      EXPECT_NEAR(pa.yaw_ego, pb.yaw_ego, 1e-5);
      EXPECT_LT((pa.velocity_ego - pb.velocity_ego).norm(), 1e-4);
      ASSERT_EQ(pb.future.points.size(), 6u);
      EXPECT_LT((pa.future.points[5] - pb.future.points[5]).norm(), 1e-4);
      EXPECT_EQ(b.agents[1].category, AgentCategory::ConstructionVehicle);
      EXPECT_EQ(b.agents[1].status, AgentStatus::Parked);
      EXPECT_EQ(b.agents[1].status_derived, s == 0);
      EXPECT_FALSE(pb.status_derived);
      EXPECT_EQ(b.agents[1].velocity_known, a.agents[1].velocity_known);
      EXPECT_TRUE(pb.velocity_known);
      EXPECT_TRUE(b.agents[1].future.points.empty());
    }
  }
  // Writing what was read gives the same file; an unknown velocity is written as null and a
  // speed source other than "recorded" by name.
  std::string first = read_file(dir.path() / kDatasetInfoFile);
  EXPECT_NE(first.find("\"velocity\":null"), std::string::npos);
  EXPECT_NE(first.find("\"ego_speed_source\":\"poses\""), std::string::npos);
  EXPECT_EQ(first.find("\"ego_speed_source\":\"recorded\""), std::string::npos);
  EXPECT_NE(first.find("\"status_derived\":true"), std::string::npos);
  EXPECT_EQ(first.find("\"status_derived\":false"), std::string::npos);
  write_dataset_info(back, dir.path());
  EXPECT_EQ(read_file(dir.path() / kDatasetInfoFile), first);
}

// Writes `doc` as the info file of a dataset whose frames all exist on disk.
std::filesystem::path dataset_with(const test::TempDir& dir, const json& doc) {
  write_text_atomic(dir.path() / kDatasetInfoFile, doc.dump(1));
  OccupancyGrid g = OccupancyGrid::empty();
  if (!doc.contains("scenes") || !doc["scenes"].is_array()) return dir.path();
  for (const auto& s : doc["scenes"]) {
    if (!s.is_object() || !s.contains("frames")) continue;
    for (const auto& f : s["frames"])
      if (f.is_object() && f.contains("token") && f["token"].is_string())
        write_labels_npz(dir.path() / "gts" / s["name"].get<std::string>() /
                             f["token"].get<std::string>() / "labels.npz",
                         g);
  }
  return dir.path();
}

json native_doc() {
  test::TempDir tmp;
  write_dataset_info(small_dataset(), tmp.path());
  return json::parse(read_file(tmp.path() / kDatasetInfoFile));
}

void expect_dataset_error(const std::filesystem::path& root, const std::string& file_fragment,
                          const std::string& fragment) {
  try {
    read_dataset(root);
    ADD_FAILURE() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file_fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(DatasetJson, RejectsBadInfoFiles) {
  {
    test::TempDir dir;
    expect_dataset_error(dir.path(), kDatasetInfoFile, "not found");
    std::filesystem::create_directories(dir.path() / "gts" / "scene-0001");
    expect_dataset_error(dir.path(), kDatasetInfoFile, "convert_nuscenes_infos.py");
    write_text_atomic(dir.path() / kDatasetInfoFile, "{\"scenes\": [");
    expect_dataset_error(dir.path(), kDatasetInfoFile, "invalid JSON");
  }
  struct Case {
    const char* name;
    std::function<void(json&)> edit;
    const char* fragment;
  };
  const std::vector<Case> cases = {
      {"nan pose",
       [](json& d) { d["scenes"][0]["frames"][1]["ego_to_global"]["translation"][0] = nullptr; },
       "scenes[0] (scene-0001).frames[1] (token tok01).ego_to_global: ego_to_global translation is "
       "NaN"},
      {"zero quaternion",
       [](json& d) {
         d["scenes"][0]["frames"][0]["ego_to_global"]["rotation"] = {0, 0, 0, 0};
       },
       "quaternion has norm"},
      {"unknown category",
       [](json& d) { d["scenes"][1]["frames"][2]["agents"][0]["category"] = "spaceship"; },
       "agents[0]: unknown category 'spaceship'"},
      {"unknown status",
       [](json& d) { d["scenes"][1]["frames"][2]["agents"][0]["status"] = "flying"; },
       "unknown status 'flying'"},
      {"short centre",
       [](json& d) {
         d["scenes"][0]["frames"][0]["agents"][1]["center"] = {1, 2};
       },
       "center has 2 values, expected 3"},
      {"five waypoints",
       [](json& d) { d["scenes"][0]["frames"][0]["ego_future"]["points"].erase(5); },
       "trajectory has 5 points, expected 6"},
      {"valid size", [](json& d) { d["scenes"][0]["frames"][2]["ego_future"]["valid"].erase(0); },
       "valid has 5 entries"},
      {"negative size", [](json& d) { d["scenes"][0]["frames"][0]["agents"][0]["size"][1] = -1; },
       "size must be positive"},
      {"command", [](json& d) { d["scenes"][0]["frames"][0]["command"] = "fly"; },
       "unknown command"},
      {"time order", [](json& d) { d["scenes"][0]["frames"][2]["timestamp"] = 0.2; },
       "not in time order"},
      {"duplicate token", [](json& d) { d["scenes"][1]["frames"][0]["token"] = "tok00"; },
       "scenes[1] (scene-0002).frames[0] (token tok00): duplicate sample token"},
      {"duplicate scene", [](json& d) { d["scenes"][1]["name"] = "scene-0001"; },
       "scenes[1] (scene-0001): duplicate scene name"},
      {"bad token", [](json& d) { d["scenes"][1]["frames"][0]["token"] = "../x"; },
       "cannot be used as a folder name"},
      {"split", [](json& d) { d["splits"]["val"] = {"scene-9999"}; },
       "names unknown scene 'scene-9999'"},
      {"no pose", [](json& d) { d["scenes"][0]["frames"][0].erase("ego_to_global"); },
       "neither 'ego_to_global'"},
      {"format", [](json& d) { d["format"] = "something-else"; }, "'format'"},
      {"version", [](json& d) { d["version"] = 99; }, "newer than this reader"},
      {"wrong type", [](json& d) { d["scenes"][0]["frames"][0]["agents"][0]["status"] = 3; },
       "agents[0]: 'status' must be a string, found number"},
      {"scene type", [](json& d) { d["scenes"][1] = "scene-0002"; },
       "$.scenes[1]: a scene must be an object"},
      {"scenes type",
       [](json& d) {
         d["scenes"] = {{"name", "x"}};
       },
       "'scenes' must be a list"},
      {"no scenes", [](json& d) { d.erase("scenes"); }, "missing field 'scenes'"},
      {"frame type", [](json& d) { d["scenes"][0]["frames"][1] = 7; },
       "scenes[0] (scene-0001).frames[1]: frame must be an object"},
      {"box format", [](json& d) { d["box_format"] = "xyz"; }, "'box_format' must be"},
      {"split type",
       [](json& d) {
         d["splits"] = {1, 2};
       },
       "'splits' must map split names"},
      {"null centre",
       [](json& d) { d["scenes"][0]["frames"][0]["agents"][0]["center"][0] = nullptr; },
       "agents[0]: center is NaN or null"},
      {"half a velocity",
       [](json& d) { d["scenes"][0]["frames"][0]["agents"][0]["velocity"][1] = nullptr; },
       "velocity is NaN or null"},
      {"speed source", [](json& d) { d["scenes"][0]["frames"][0]["ego_speed_source"] = "guess"; },
       "unknown ego_speed_source"},
      {"derived flag",
       [](json& d) { d["scenes"][0]["frames"][0]["agents"][0]["status_derived"] = "yes"; },
       "agents[0]: 'status_derived' must be true or false"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    test::TempDir dir;
    json doc = native_doc();
    c.edit(doc);
    expect_dataset_error(dataset_with(dir, doc), kDatasetInfoFile, c.fragment);
  }
}

// The scenes are read on several threads: with many scenes and errors in several of them, the
// error raised is always the first in file order, and a good file reads the same every time.
TEST(DatasetJson, ManyScenesFirstErrorInFileOrder) {
  Dataset ds;
  for (int s = 0; s < 64; ++s) {
    Scene scene = small_dataset().scenes[size_t(s % 2)];
    scene.name = "scene-" + std::to_string(1000 + s);
    for (Frame& f : scene.frames) f.token = "t" + std::to_string(s) + "_" + f.token;
    ds.scenes.push_back(scene);
    ds.splits[s % 5 ? "train" : "val"].push_back(scene.name);
  }
  test::TempDir dir;
  write_frames(dir.path(), ds);
  write_dataset_info(ds, dir.path());
  for (int run = 0; run < 3; ++run) {
    const Dataset back = read_dataset(dir.path());
    ASSERT_EQ(back.scenes.size(), 64u);
    for (size_t s = 0; s < 64; ++s) {
      EXPECT_EQ(back.scenes[s].name, ds.scenes[s].name);
      ASSERT_EQ(back.scenes[s].frames.size(), 3u);
      EXPECT_EQ(back.scenes[s].frames[2].token, ds.scenes[s].frames[2].token);
      EXPECT_EQ(back.scenes[s].frames[1].agents[1].status, ds.scenes[s].frames[1].agents[1].status);
    }
    EXPECT_EQ(back.splits.at("val").size(), 13u);
  }
  const json good = json::parse(read_file(dir.path() / kDatasetInfoFile));
  auto expect_first = [&](const std::function<void(json&)>& edit, const std::string& fragment) {
    json doc = good;
    edit(doc);
    write_text_atomic(dir.path() / kDatasetInfoFile, doc.dump());
    for (int run = 0; run < 3; ++run) expect_dataset_error(dir.path(), kDatasetInfoFile, fragment);
  };
  // Errors in scenes 50, 40 and 41: scene 40's is raised.
  expect_first(
      [](json& d) {
        d["scenes"][50]["frames"][0]["agents"][0]["category"] = "spaceship";
        d["scenes"][41]["frames"][1]["command"] = "fly";
        d["scenes"][40]["frames"][2]["agents"][1]["size"][0] = -1;
      },
      "scenes[40] (scene-1040).frames[2] (token t40_tok02).agents[1]: size must be positive");
  // A duplicate scene name (scene 30 named as scene 3) before a bad frame of a later scene.
  expect_first(
      [](json& d) {
        d["scenes"][30]["name"] = "scene-1003";
        d["scenes"][31]["frames"][0]["timestamp"] = 9.0;
      },
      "scenes[30] (scene-1003): duplicate scene name");
  // A duplicate token across scenes, and a bad frame in the scene after it.
  expect_first(
      [](json& d) {
        d["scenes"][20]["frames"][1]["token"] = "t7_tok10";
        d["scenes"][21]["frames"][1]["ego_to_global"]["rotation"] = {0, 0, 0, 0};
      },
      "scenes[20] (scene-1020).frames[1] (token t7_tok10): duplicate sample token");
  // Missing frames on disk: the first in file order.
  write_text_atomic(dir.path() / kDatasetInfoFile, good.dump());
  std::filesystem::remove(frame_labels_path(dir.path(), ds.scenes[60], ds.scenes[60].frames[0]));
  std::filesystem::remove(frame_labels_path(dir.path(), ds.scenes[33], ds.scenes[33].frames[2]));
  for (int run = 0; run < 3; ++run)
    expect_dataset_error(dir.path(), "gts/scene-1033/t33_tok12/labels.npz", "missing on disk");
}

TEST(DatasetJson, LiteralNaNIsRejected) {
  // Python's json.dump writes NaN unless told not to; it is not JSON, and says so.
  test::TempDir dir;
  std::string text = native_doc().dump();
  size_t at = text.find("\"translation\":[") + 15;
  text.replace(at, text.find(',', at) - at, "NaN");
  write_text_atomic(dir.path() / kDatasetInfoFile, text);
  expect_dataset_error(dir.path(), kDatasetInfoFile, "invalid JSON");
  // And so is anything after the top-level object, or a top level that is no object.
  write_text_atomic(dir.path() / kDatasetInfoFile, native_doc().dump() + " {}");
  expect_dataset_error(dir.path(), kDatasetInfoFile, "invalid JSON");
  write_text_atomic(dir.path() / kDatasetInfoFile, "[1, 2]");
  expect_dataset_error(dir.path(), kDatasetInfoFile, "must hold a JSON object");
}

TEST(DatasetJson, MissingFrameOnDisk) {
  test::TempDir dir;
  Dataset ds = small_dataset();
  write_frames(dir.path(), ds);
  write_dataset_info(ds, dir.path());
  std::filesystem::remove(frame_labels_path(dir.path(), ds.scenes[1], ds.scenes[1].frames[1]));
  expect_dataset_error(dir.path(), "gts/scene-0002/tok11/labels.npz", "missing on disk");
}

TEST(DatasetJson, WriteRejectsBadDatasets) {
  test::TempDir dir;
  Dataset ds = small_dataset();
  ds.scenes[0].frames[0].ego_to_global.translation().x() = std::nan("");
  EXPECT_THROW(write_dataset_info(ds, dir.path()), Error);
  ds = small_dataset();
  ds.scenes[0].frames[0].ego_future.frame = CoordFrame::Lidar;
  EXPECT_THROW(write_dataset_info(ds, dir.path()), Error);
  ds = small_dataset();
  ds.splits["test"] = {"nope"};
  EXPECT_THROW(write_dataset_info(ds, dir.path()), Error);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / kDatasetInfoFile));
}

// A VAD/OccWorld-style frame: LiDAR frame (x right, y forward), per-step offsets, one-hot command.
json vad_frame(const std::string& token, double timestamp_us) {
  return json{
      {"token", token},
      {"timestamp_us", timestamp_us},
      {"ego2global_translation", {600.0, 1600.0, 0.0}},
      {"ego2global_rotation", {std::cos(0.25), 0.0, 0.0, std::sin(0.25)}},
      {"lidar2ego_translation", {0.943713, 0.0, 1.84023}},
      {"lidar2ego_rotation", {std::sqrt(0.5), 0.0, 0.0, -std::sqrt(0.5)}},
      // Forward 2 m per step, drifting right 0.5 m per step: ends 3 m to the right.
      {"gt_ego_fut_trajs",
       {{0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}}},
      {"gt_ego_fut_masks", {1, 1, 1, 1, 1, 0}},
      {"gt_ego_fut_cmd", {1, 0, 0}},
      {"gt_boxes",
       {{1.0, 10.0, -1.0, 2.0, 4.5, 1.6, -M_PI},
        {0.0, -5.0, -1.0, 0.5, 0.5, 1.0, -M_PI / 2},
        {3.0, 3.0, -1.0, 0.5, 0.5, 1.0, 0.0}}},
      {"gt_names", {"car", "traffic_cone", "movable_object.debris"}},
      {"gt_velocity", {{0.0, 5.0}, {0.0, 0.0}, {0.0, 0.0}}},
      {"gt_agent_fut_trajs",
       {std::vector<double>(12, 0.0),
        {1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0},
        std::vector<double>(12, 0.0)}},
      {"gt_agent_fut_masks", {{1, 1, 1, 1, 1, 1}, {1, 1, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 0}}},
      {"gt_ins_tokens", {"inst-a", "inst-b", "inst-c"}},
      {"gt_attrs", {"vehicle.moving", "", ""}},
      {"can_bus", std::vector<double>{0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3.0, 4.0, 0, 0, 0}},
  };
}

json one_scene(const std::string& name, std::vector<json> frames) {
  json s = json::object();
  s["name"] = name;
  s["frames"] = json(std::move(frames));
  return s;
}

TEST(DatasetJson, VadFieldsAreConvertedToTheEgoFrame) {
  test::TempDir dir;
  json doc = {{"scenes", json::array({one_scene("scene-0061", {vad_frame("a0", 1.5e15),
                                                               vad_frame("a1", 1.5e15 + 5e5)})})},
              {"splits", {{"val", {"scene-0061"}}}}};
  Dataset ds = read_dataset(dataset_with(dir, doc));
  ASSERT_EQ(ds.scenes.size(), 1u);
  const Frame& f = ds.scenes[0].frames[0];
  EXPECT_NEAR(f.timestamp, 0.0, 1e-12);
  EXPECT_NEAR(ds.scenes[0].frames[1].timestamp, 0.5, 1e-9);
  EXPECT_LT((f.ego_to_global.translation() - Eigen::Vector3d(600, 1600, 0)).norm(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(f.ego_to_global.linear()).angle(), 0.5, 1e-12);
  // Ego future: LiDAR (x right, y forward) offsets become cumulative ego (x forward, y left).
  ASSERT_EQ(f.ego_future.points.size(), 6u);
  EXPECT_EQ(f.ego_future.frame, CoordFrame::Ego);
  EXPECT_NEAR(f.ego_future.points[5].x(), 12.0, 1e-9);
  EXPECT_NEAR(f.ego_future.points[5].y(), -3.0, 1e-9);
  EXPECT_NEAR(f.ego_future.points[0].x(), 2.0, 1e-9);
  EXPECT_FALSE(f.ego_future.valid[5]);
  EXPECT_TRUE(f.ego_future.valid[4]);
  // One-hot (right, left, straight) and the FACTS.md rule agree: 3 m to the right.
  EXPECT_EQ(f.command, DrivingCommand::TurnRight);
  EXPECT_EQ(command_from_final_offset(f.ego_future.points[5]), DrivingCommand::TurnRight);
  EXPECT_NEAR(f.ego_speed, 5.0, 1e-12);  // |CAN bus velocity (3, 4, 0)|

  // The debris box is not one of the ten classes: skipped, not an error.
  ASSERT_EQ(f.agents.size(), 2u);
  const AgentBox& car = f.agents[0];
  EXPECT_EQ(car.category, AgentCategory::Car);
  EXPECT_EQ(car.status, AgentStatus::Moving);
  // Centre: LiDAR (1, 10, -1) -> ego (10 + 0.9437, -1, -1 + 1.8402).
  EXPECT_NEAR(car.center_ego.x(), 10.943713, 1e-6);
  EXPECT_NEAR(car.center_ego.y(), -1.0, 1e-6);
  EXPECT_NEAR(car.center_ego.z(), 0.84023, 1e-6);
  // wlh (2, 4.5, 1.6) -> length 4.5, width 2; SECOND yaw -pi -> LiDAR yaw pi/2 (along LiDAR y)
  // -> ego yaw 0 (along ego x).
  EXPECT_NEAR(car.size.x(), 4.5, 1e-12);
  EXPECT_NEAR(car.size.y(), 2.0, 1e-12);
  EXPECT_NEAR(std::remainder(car.yaw_ego, 2 * M_PI), 0.0, 1e-9);
  EXPECT_NEAR(car.velocity_ego.x(), 5.0, 1e-9);
  EXPECT_NEAR(car.velocity_ego.y(), 0.0, 1e-9);
  ASSERT_EQ(car.future.points.size(), 6u);
  EXPECT_LT((car.future.points[5] - car.center_ego.head<2>()).norm(), 1e-9);  // standing still

  const AgentBox& cone = f.agents[1];
  EXPECT_EQ(cone.category, AgentCategory::TrafficCone);
  EXPECT_EQ(cone.status, AgentStatus::None);
  // SECOND yaw -pi/2 -> LiDAR yaw 0 (along LiDAR x = ego -y) -> ego yaw -pi/2.
  EXPECT_NEAR(cone.yaw_ego, -M_PI / 2, 1e-9);
  // Moves 1 m per step to the LiDAR right = ego -y.
  EXPECT_NEAR(cone.future.points[2].y() - cone.center_ego.y(), -3.0, 1e-9);
  EXPECT_NEAR(cone.future.points[2].x() - cone.center_ego.x(), 0.0, 1e-9);
  EXPECT_EQ(cone.future.valid, (std::vector<bool>{true, true, true, false, false, false}));
  // Instance tokens become per-scene track ids, stable across frames.
  EXPECT_EQ(car.track_id, ds.scenes[0].frames[1].agents[0].track_id);
  EXPECT_NE(car.track_id, cone.track_id);
}

// Real nuScenes: boxes without a velocity (NaN -> null through the converter) are kept as
// "velocity unknown"; NaN in a box centre or a pose is still corruption.
TEST(DatasetJson, VadUnknownVelocity) {
  test::TempDir dir;
  json f = vad_frame("v0", 1e15);
  f["gt_velocity"][1] = {nullptr, nullptr};
  json g = vad_frame("v1", 1e15 + 5e5);
  g.erase("gt_velocity");  // velocity in gt_boxes columns 7, 8 (mmdet3d style)
  g["gt_boxes"] = {{1.0, 10.0, -1.0, 2.0, 4.5, 1.6, -M_PI, nullptr, nullptr},
                   {0.0, -5.0, -1.0, 0.5, 0.5, 1.0, -M_PI / 2, 0.0, 2.0},
                   {3.0, 3.0, -1.0, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0}};
  json doc = {{"scenes", json::array({one_scene("s", {f, g})})}};
  Dataset ds = read_dataset(dataset_with(dir, doc));
  const auto& a = ds.scenes[0].frames[0].agents;
  ASSERT_EQ(a.size(), 2u);
  EXPECT_TRUE(a[0].velocity_known);
  EXPECT_NEAR(a[0].velocity_ego.x(), 5.0, 1e-9);
  EXPECT_FALSE(a[1].velocity_known);
  EXPECT_EQ(a[1].velocity_ego, Eigen::Vector2d::Zero());
  const auto& b = ds.scenes[0].frames[1].agents;
  EXPECT_FALSE(b[0].velocity_known);
  EXPECT_TRUE(b[1].velocity_known);
  EXPECT_NEAR(b[1].velocity_ego.x(), 2.0, 1e-9);  // LiDAR y (forward) = ego x

  // Written and read back in our dialect, unknown stays unknown.
  test::TempDir out;
  write_frames(out.path(), ds);
  write_dataset_info(ds, out.path());
  Dataset back = read_dataset(out.path());
  EXPECT_FALSE(back.scenes[0].frames[0].agents[1].velocity_known);
  EXPECT_FALSE(back.scenes[0].frames[1].agents[0].velocity_known);
  EXPECT_TRUE(back.scenes[0].frames[1].agents[1].velocity_known);

  struct Case {
    const char* name;
    std::function<void(json&)> edit;
    const char* fragment;
  };
  const std::vector<Case> cases = {
      {"null centre", [](json& f) { f["gt_boxes"][0][1] = nullptr; }, "gt_boxes is NaN or null"},
      {"null yaw", [](json& f) { f["gt_boxes"][2][6] = nullptr; }, "gt_boxes is NaN or null"},
      {"null rotation", [](json& f) { f["ego2global_rotation"][0] = nullptr; },
       "ego2global_rotation is NaN or null"},
      {"null future", [](json& f) { f["gt_agent_fut_trajs"][1][3] = nullptr; },
       "gt_agent_fut_trajs is NaN or null"},
      {"string velocity", [](json& f) { f["gt_velocity"][0][0] = "fast"; },
       "gt_velocity must be a number"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    test::TempDir bad;
    json e = vad_frame("e0", 1e15);
    c.edit(e);
    expect_dataset_error(dataset_with(bad, {{"scenes", json::array({one_scene("s", {e})})}}),
                         kDatasetInfoFile, c.fragment);
  }
}

// OccWorld's infos carry an all-zero can_bus: the speed then comes from the poses.
TEST(DatasetJson, EgoSpeedFromPoses) {
  test::TempDir dir;
  std::vector<json> frames;
  const double heading = 0.6;
  for (int i = 0; i < 4; ++i) {
    json f = vad_frame("p" + std::to_string(i), 1e15 + 5e5 * i);
    f["can_bus"] = std::vector<double>(18, 0.0);
    // 5 m/s along the heading for the first three frames, then 1 s of standing still.
    const double d = 2.5 * std::min(i, 2);
    f["ego2global_translation"] = {600.0 + d * std::cos(heading), 1600.0 + d * std::sin(heading),
                                   0.0};
    if (i == 3) f["timestamp_us"] = 1e15 + 5e5 * 2 + 1e6;
    frames.push_back(f);
  }
  frames[1].erase("can_bus");  // a missing CAN bus is treated alike
  json can = vad_frame("q0", 2e15);
  json stated = vad_frame("q1", 2e15 + 5e5);
  stated["ego_speed"] = 7.5;
  json native = native_doc()["scenes"][0]["frames"][0];
  native["token"] = "n0";
  native.erase("ego_speed");  // our dialect without a speed: from the poses as well
  json native2 = native_doc()["scenes"][0]["frames"][1];
  native2["token"] = "n1";
  native2.erase("ego_speed");
  json doc = {{"scenes", json::array({one_scene("s", frames), one_scene("t", {can, stated}),
                                      one_scene("u", {native, native2})})}};
  Dataset ds = read_dataset(dataset_with(dir, doc));
  const auto& f = ds.scenes[0].frames;
  for (const auto& fr : f) EXPECT_EQ(fr.ego_speed_source, EgoSpeedSource::Poses) << fr.token;
  EXPECT_NEAR(f[0].ego_speed, 5.0, 1e-6);  // one-sided at the start
  EXPECT_NEAR(f[1].ego_speed, 5.0, 1e-6);  // central difference
  EXPECT_NEAR(f[2].ego_speed, 2.5 / 1.5, 1e-6);
  EXPECT_NEAR(f[3].ego_speed, 0.0, 1e-9);
  EXPECT_EQ(ds.scenes[1].frames[0].ego_speed_source, EgoSpeedSource::CanBus);
  EXPECT_NEAR(ds.scenes[1].frames[0].ego_speed, 5.0, 1e-12);
  EXPECT_EQ(ds.scenes[1].frames[1].ego_speed_source, EgoSpeedSource::Recorded);
  EXPECT_NEAR(ds.scenes[1].frames[1].ego_speed, 7.5, 1e-12);
  const auto& u = ds.scenes[2].frames;
  EXPECT_EQ(u[0].ego_speed_source, EgoSpeedSource::Poses);
  const double moved = (u[1].ego_to_global.translation() - u[0].ego_to_global.translation()).norm();
  EXPECT_NEAR(u[0].ego_speed, moved / 0.5, 1e-9);

  // The source survives our dialect's write and read, byte for byte.
  test::TempDir out;
  write_frames(out.path(), ds);
  write_dataset_info(ds, out.path());
  Dataset back = read_dataset(out.path());
  EXPECT_EQ(back.scenes[0].frames[2].ego_speed_source, EgoSpeedSource::Poses);
  EXPECT_EQ(back.scenes[1].frames[0].ego_speed_source, EgoSpeedSource::CanBus);
  EXPECT_EQ(back.scenes[1].frames[1].ego_speed_source, EgoSpeedSource::Recorded);
  std::string first = read_file(out.path() / kDatasetInfoFile);
  write_dataset_info(back, out.path());
  EXPECT_EQ(read_file(out.path() / kDatasetInfoFile), first);
}

// A VAD frame with the given boxes (LiDAR velocities; NaN = unknown) and instance tokens.
json vad_boxes_frame(const std::string& token, double timestamp_us,
                     const std::vector<std::string>& names,
                     const std::vector<std::pair<double, double>>& velocities) {
  json f = vad_frame(token, timestamp_us);
  json boxes = json::array(), velo = json::array(), inst = json::array(), fut = json::array(),
       masks = json::array();
  for (size_t k = 0; k < names.size(); ++k) {
    boxes.push_back({double(k), 5.0, -1.0, 0.8, 1.9, 1.6, -M_PI});
    if (std::isnan(velocities[k].first))
      velo.push_back({nullptr, nullptr});
    else
      velo.push_back({velocities[k].first, velocities[k].second});
    inst.push_back("inst-" + std::to_string(k));
    fut.push_back(std::vector<double>(12, 0.0));
    masks.push_back({1, 1, 1, 1, 1, 1});
  }
  f["gt_boxes"] = boxes;
  f["gt_names"] = names;
  f["gt_velocity"] = velo;
  f["gt_ins_tokens"] = inst;
  f["gt_agent_fut_trajs"] = fut;
  f["gt_agent_fut_masks"] = masks;
  f.erase("gt_attrs");
  return f;
}

// Infos without attributes: statuses derived from class and velocity (docs/DATA.md), marked.
TEST(DatasetJson, VadStatusesDerived) {
  const double nan = std::nan("");
  const std::vector<std::string> names = {"car",          "car",        "car",     "bus",
                                          "pedestrian",   "pedestrian", "bicycle", "motorcycle",
                                          "traffic_cone", "barrier",    "truck"};
  // Per frame, LiDAR (vx, vy): the third car waits, then drives; the bicycle waits, then rides.
  auto velocities = [&](int i) {
    return std::vector<std::pair<double, double>>{
        {0.0, 5.0},                 // car driving
        {0.05, 0.1},                // car parked (velocity jitter)
        {0.0, i == 2 ? 3.0 : 0.0},  // car stopped in frames 0, 1
        {0.0, 0.1},                 // bus at a stop
        {0.0, 1.2},                 // pedestrian walking
        {nan, nan},                 // pedestrian without a velocity
        {0.0, i == 0 ? 0.0 : 4.0},  // bicycle waiting in frame 0
        {0.1, 0.0},                 // motorcycle parked
        {0.0, 0.0},                 // cone
        {0.0, 0.0},                 // barrier
        {0.0, 0.15}};               // truck parked
  };
  test::TempDir dir;
  std::vector<json> frames;
  for (int i = 0; i < 3; ++i)
    frames.push_back(
        vad_boxes_frame("d" + std::to_string(i), 1e15 + 5e5 * i, names, velocities(i)));
  json with_attrs = vad_boxes_frame("e0", 2e15, {"car", "pedestrian", "bicycle"},
                                    {{0.0, 5.0}, {0.0, 0.0}, {0.0, 0.0}});
  with_attrs["gt_attrs"] = {"vehicle.parked", "sitting_lying_down", "with_rider"};  // short names
  json doc = {{"scenes", json::array({one_scene("s", frames), one_scene("t", {with_attrs})})}};
  Dataset ds = read_dataset(dataset_with(dir, doc));
  using S = AgentStatus;
  const std::vector<std::vector<S>> want = {
      {S::Moving, S::Parked, S::Stopped, S::Stopped, S::Moving, S::None, S::WithRider,
       S::WithoutRider, S::None, S::None, S::Parked},
      {S::Moving, S::Parked, S::Stopped, S::Stopped, S::Moving, S::None, S::WithRider,
       S::WithoutRider, S::None, S::None, S::Parked},
      {S::Moving, S::Parked, S::Moving, S::Stopped, S::Moving, S::None, S::WithRider,
       S::WithoutRider, S::None, S::None, S::Parked}};
  for (int i = 0; i < 3; ++i) {
    const auto& agents = ds.scenes[0].frames[size_t(i)].agents;
    ASSERT_EQ(agents.size(), names.size());
    for (size_t k = 0; k < names.size(); ++k) {
      SCOPED_TRACE("frame " + std::to_string(i) + " box " + std::to_string(k));
      EXPECT_EQ(agents[k].status, want[size_t(i)][k]) << status_name(agents[k].status);
      // No status for cones, barriers and boxes without a velocity, and none marked derived.
      EXPECT_EQ(agents[k].status_derived, want[size_t(i)][k] != S::None);
    }
  }
  // The bicycle waiting in frame 0 rides later: with rider. Attributes, when given, are read.
  const auto& e = ds.scenes[1].frames[0].agents;
  EXPECT_EQ(e[0].status, S::Parked);
  EXPECT_EQ(e[1].status, S::NotStanding);
  EXPECT_EQ(e[2].status, S::WithRider);
  for (const auto& a : e) EXPECT_FALSE(a.status_derived);

  // Derived statuses stay marked through our dialect.
  test::TempDir out;
  write_frames(out.path(), ds);
  write_dataset_info(ds, out.path());
  Dataset back = read_dataset(out.path());
  EXPECT_TRUE(back.scenes[0].frames[0].agents[2].status_derived);
  EXPECT_EQ(back.scenes[0].frames[0].agents[2].status, S::Stopped);
  EXPECT_FALSE(back.scenes[0].frames[0].agents[8].status_derived);
  EXPECT_FALSE(back.scenes[1].frames[0].agents[1].status_derived);
}

TEST(DatasetJson, VadDefaultsAndErrors) {
  {
    // No lidar2ego: nominal nuScenes calibration; mmdet3d >= 1.0 boxes (lwh, yaw as is).
    test::TempDir dir;
    json f = vad_frame("b0", 1e15);
    f.erase("lidar2ego_translation");
    f.erase("lidar2ego_rotation");
    f.erase("can_bus");
    f.erase("gt_ego_fut_cmd");
    json doc = {{"box_format", "lwh"}, {"scenes", json::array({one_scene("s", {f})})}};
    Dataset ds = read_dataset(dataset_with(dir, doc));
    const Frame& fr = ds.scenes[0].frames[0];
    EXPECT_NEAR(fr.agents[0].center_ego.x(), 10.943713, 1e-5);
    EXPECT_NEAR(fr.agents[0].size.x(), 2.0, 1e-12);     // lwh: length first
    EXPECT_NEAR(fr.agents[0].yaw_ego, M_PI / 2, 1e-5);  // -pi (LiDAR) - pi/2 -> wraps to pi/2
    EXPECT_EQ(fr.command, DrivingCommand::TurnRight);   // from the final offset
    EXPECT_NEAR(fr.ego_speed, std::hypot(0.5, 2.0) / 0.5, 1e-5);
    EXPECT_EQ(fr.ego_speed_source, EgoSpeedSource::EgoFuture);  // one frame: no poses to use
  }
  struct Case {
    const char* name;
    std::function<void(json&)> edit;
    const char* fragment;
  };
  const std::vector<Case> cases = {
      {"nan pose", [](json& f) { f["ego2global_translation"][2] = nullptr; },
       "ego2global_translation is NaN"},
      {"unknown name", [](json& f) { f["gt_names"][1] = "ufo"; },
       "gt_boxes[1]: unknown category 'ufo'"},
      {"names count", [](json& f) { f["gt_names"].erase(0); },
       "gt_names has 2 entries for 3 gt_boxes"},
      {"traj rows", [](json& f) { f["gt_ego_fut_trajs"].erase(0); }, "gt_ego_fut_trajs has 5 rows"},
      {"agent traj", [](json& f) { f["gt_agent_fut_trajs"][0].erase(0); },
       "gt_agent_fut_trajs has 11 values"},
      {"cmd",
       [](json& f) {
         f["gt_ego_fut_cmd"] = {0, 0, 0};
       },
       "not a one-hot"},
      {"box cols",
       [](json& f) {
         f["gt_boxes"][0] = {1, 2, 3};
       },
       "gt_boxes"},
      {"attr", [](json& f) { f["gt_attrs"][0] = "vehicle.flying"; }, "unknown attribute"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    test::TempDir dir;
    json f = vad_frame("c0", 1e15);
    c.edit(f);
    json doc = {{"scenes", json::array({one_scene("s", {f})})}};
    expect_dataset_error(dataset_with(dir, doc), kDatasetInfoFile, c.fragment);
  }
}

}  // namespace
}  // namespace occ
