// Writes the fuzz targets' seed corpora (tests/fuzz/seeds/<target>/) with the project's own
// writers, on small grids so that each seed is a few hundred bytes to a few kB: libFuzzer mutates
// small inputs far faster. Run by `scripts/fuzz.sh --seeds`; the output is committed.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "analysis/forecast_io.h"
#include "model/safetensors.h"
#include "model/token_io.h"
#include "model/tokenizer_config.h"
#include "scenes/atomic_file.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using namespace occ;
using nlohmann::json;

namespace {

fs::path g_out;

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  write_text_atomic(g_out / target / name, bytes);
}
void put(const std::string& target, const std::string& name, const std::vector<uint8_t>& bytes) {
  write_file_atomic(g_out / target / name, bytes.data(), bytes.size());
}

GridSpec small_grid() {
  GridSpec s;
  s.nx = 4;
  s.ny = 4;
  s.nz = 2;
  return s;
}

OccupancyGrid small_labels(bool masks) {
  OccupancyGrid g = OccupancyGrid::empty(small_grid());
  for (size_t i = 0; i < g.semantics.size(); ++i) g.semantics[i] = uint8_t((i * 7) % 18);
  if (masks) {
    g.mask_lidar.assign(g.semantics.size(), 1);
    g.mask_camera.assign(g.semantics.size(), 0);
    g.mask_camera[3] = 1;
  }
  return g;
}

NpyArray array_of(const std::string& descr, std::vector<size_t> shape, bool fortran = false) {
  NpyArray a;
  a.descr = descr;
  a.shape = std::move(shape);
  a.fortran_order = fortran;
  a.data.resize(a.element_count() * a.item_size());
  for (size_t i = 0; i < a.data.size(); ++i) a.data[i] = uint8_t(i * 31 + 7);
  return a;
}

// A .npy image with a hand-written header, for format versions the writer does not produce.
std::string npy_with_header(int major, const std::string& header, const std::string& payload) {
  std::string h = header;
  const size_t len_bytes = major == 1 ? 2 : 4;
  while ((6 + 2 + len_bytes + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out = "\x93NUMPY";
  out += char(major);
  out += char(0);
  for (size_t i = 0; i < len_bytes; ++i) out += char(uint8_t(h.size() >> (8 * i)));
  return out + h + payload;
}

std::vector<uint8_t> file_bytes(const fs::path& p) {
  const std::string s = read_file(p);
  return std::vector<uint8_t>(s.begin(), s.end());
}

void npy_seeds() {
  put("npy", "u1_3d.npy", serialize_npy(array_of("|u1", {4, 4, 2})));
  put("npy", "f4_2d.npy", serialize_npy(array_of("<f4", {3, 2})));
  put("npy", "f8_fortran.npy", serialize_npy(array_of("<f8", {2, 3}, true)));
  put("npy", "i8_scalar.npy", serialize_npy(array_of("<i8", {})));
  put("npy", "b1_empty.npy", serialize_npy(array_of("|b1", {0, 5})));
  put("npy", "i2_be.npy", serialize_npy(array_of(">i2", {5})));
  put("npy", "c16.npy", serialize_npy(array_of("<c16", {1})));
  put("npy", "v2.npy",
      npy_with_header(2, "{'descr': '<u2', 'fortran_order': False, 'shape': (2, 2), }",
                      std::string(8, '\x01')));
  put("npy", "v3_long.npy",
      npy_with_header(3, "{\"descr\": \"<i4\", \"fortran_order\": True, \"shape\": (1L, 2L)}",
                      std::string(8, '\x02')));
}

void npz_seeds(const fs::path& tmp) {
  write_labels_npz(tmp / "labels.npz", small_labels(true));
  put("npz", "labels_masks.npz", file_bytes(tmp / "labels.npz"));
  write_labels_npz(tmp / "labels.npz", small_labels(false));
  put("npz", "labels.npz", file_bytes(tmp / "labels.npz"));
  NpyArray sem = array_of("|u1", {4, 4, 2});
  for (auto& v : sem.data) v %= 18;
  write_npz(tmp / "stored.npz", {{"semantics", sem}, {"extra", array_of("<f4", {2})}}, false);
  put("npz", "stored.npz", file_bytes(tmp / "stored.npz"));
  NpyArray fortran = sem;
  fortran.fortran_order = true;
  write_npz(tmp / "fortran.npz", {{"semantics", fortran}}, true);
  put("npz", "fortran.npz", file_bytes(tmp / "fortran.npz"));
  write_npz(tmp / "empty.npz", {}, true);
  put("npz", "empty.npz", file_bytes(tmp / "empty.npz"));
}

void forecast_seeds(const fs::path& tmp) {
  Forecast f;
  f.scene = "scene-0001";
  f.token = "tok";
  for (int t = 0; t < 2; ++t) f.steps.push_back(small_labels(false));
  f.ego_trajectory.frame = CoordFrame::Ego;
  f.ego_trajectory.points = {{1.0, 0.1}, {2.1, 0.3}};
  f.ego_trajectory.valid = {true, true};
  write_forecast(tmp, f);
  put("forecast_archive", "forecast.npz", file_bytes(forecast_sample_path(tmp, f.scene, f.token)));
  // A float64 trajectory, as numpy writes by default.
  NpyArray sem = array_of("|u1", {2, 4, 4, 2});
  for (auto& v : sem.data) v %= 18;
  write_npz(tmp / "f8.npz", {{"semantics", sem}, {"ego_traj", array_of("<f8", {2, 2})}}, true);
  put("forecast_archive", "f8_traj.npz", file_bytes(tmp / "f8.npz"));

  ForecastManifest m;
  m.method = "warp";
  m.grid = small_grid();
  m.dataset = "data/gen";
  m.split = "val";
  m.notes = "seed";
  write_forecast_manifest(tmp, m);
  put("forecast_manifest", "forecast.json", read_file(tmp / kForecastManifestFile));
  put("forecast_manifest", "minimal.json",
      std::string(R"({"format": "occ-forecast", "version": 1, "method": "copy", "horizon": 6})"));
}

Dataset small_dataset() {
  Dataset ds;
  for (int s = 0; s < 2; ++s) {
    Scene scene;
    scene.name = "scene-000" + std::to_string(s);
    for (int i = 0; i < 2; ++i) {
      Frame f;
      f.token = scene.name + "-f" + std::to_string(i);
      f.timestamp = 0.5 * i;
      f.ego_to_global = Eigen::Isometry3d::Identity();
      f.ego_to_global.translation() = Eigen::Vector3d(10.0 * i, 2.0, 0.0);
      f.ego_speed = 4.2;
      f.command = DrivingCommand::GoStraight;
      f.ego_future.frame = CoordFrame::Ego;
      for (int t = 0; t < kFutureSteps; ++t) {
        f.ego_future.points.emplace_back(2.0 * (t + 1), 0.1 * t);
        f.ego_future.valid.push_back(t < 5);
      }
      AgentBox a;
      a.track_id = 3;
      a.category = AgentCategory::Car;
      a.status = AgentStatus::Moving;
      a.center_ego = Eigen::Vector3d(12.4, -3.1, 0.9);
      a.size = Eigen::Vector3d(4.6, 1.9, 1.7);
      a.yaw_ego = 0.02;
      a.velocity_ego = Eigen::Vector2d(3.0, 0.0);
      a.future = f.ego_future;
      f.agents.push_back(a);
      scene.frames.push_back(f);
    }
    ds.scenes.push_back(scene);
  }
  ds.splits["train"] = {"scene-0000"};
  ds.splits["val"] = {"scene-0001"};
  return ds;
}

json vad_frame(const std::string& token, double timestamp_us) {
  return json{
      {"token", token},
      {"timestamp_us", timestamp_us},
      {"ego2global_translation", {600.0, 1600.0, 0.0}},
      {"ego2global_rotation", {std::cos(0.25), 0.0, 0.0, std::sin(0.25)}},
      {"lidar2ego_translation", {0.943713, 0.0, 1.84023}},
      {"lidar2ego_rotation", {std::sqrt(0.5), 0.0, 0.0, -std::sqrt(0.5)}},
      {"gt_ego_fut_trajs",
       {{0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}, {0.5, 2.0}}},
      {"gt_ego_fut_masks", {1, 1, 1, 1, 1, 0}},
      {"gt_ego_fut_cmd", {1, 0, 0}},
      {"gt_boxes",
       {{1.0, 10.0, -1.0, 2.0, 4.5, 1.6, -3.14, 0.0, 5.0},
        {0.0, -5.0, -1.0, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0}}},
      {"gt_names", {"car", "movable_object.debris"}},
      {"gt_velocity", {{0.0, 5.0}, {0.0, 0.0}}},
      {"gt_agent_fut_trajs", {std::vector<double>(12, 0.5), std::vector<double>(12, 0.0)}},
      {"gt_agent_fut_masks", {{1, 1, 1, 1, 1, 1}, {0, 0, 0, 0, 0, 0}}},
      {"gt_ins_tokens", {"inst-a", "inst-b"}},
      {"gt_attrs", {"vehicle.moving", ""}},
      {"can_bus", std::vector<double>{0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3.0, 4.0, 0, 0, 0}},
  };
}

void dataset_seeds(const fs::path& tmp) {
  write_dataset_info(small_dataset(), tmp);
  put("dataset_info", "native.json", read_file(tmp / kDatasetInfoFile));
  json vad = {
      {"box_format", "wlh_second"},
      {"scenes",
       json::array({json{{"name", "scene-0061"},
                         {"frames", {vad_frame("a0", 1.5e15), vad_frame("a1", 1.5e15 + 5e5)}}}})},
      {"splits", {{"val", {"scene-0061"}}}}};
  put("dataset_info", "vad.json", vad.dump());
  json lwh = vad;
  lwh["box_format"] = "lwh";
  lwh["scenes"][0]["frames"][0]["instance_inds"] = {4, 5};
  lwh["scenes"][0]["frames"][0].erase("gt_ins_tokens");
  put("dataset_info", "vad_lwh.json", lwh.dump());
}

void model_seeds(const fs::path& tmp) {
  model::SafeTensors st;
  st.metadata["step"] = "42";
  for (auto [name, dtype] : {std::pair{"a.weight", model::DType::F32},
                             {"b.bias", model::DType::F16},
                             {"c.codes", model::DType::I64},
                             {"d.mask", model::DType::U8}}) {
    model::TensorData t;
    t.dtype = dtype;
    t.shape = {2, 3};
    t.bytes.resize(6 * model::dtype_size(dtype));
    for (size_t i = 0; i < t.bytes.size(); ++i) t.bytes[i] = uint8_t(i * 13);
    st.tensors[name] = t;
  }
  put("safetensors", "four.safetensors", model::serialize_safetensors(st));
  model::TensorData scalar;
  scalar.dtype = model::DType::BF16;
  scalar.bytes = {1, 2};
  put("safetensors", "scalar.safetensors", model::serialize_safetensors({{{"s", scalar}}, {}}));

  for (const char* name : {"default", "default-balanced", "paper", "paper-qa"})
    put("tokenizer_config", std::string(name) + ".json",
        read_file(model::model_data_dir() / "configs" / (std::string(name) + ".json")));
  put("tokenizer_config", "partial.json",
      std::string(
          R"({"name": "tiny", "grid_x": 16, "grid_y": 16, "grid_z": 4, "downsample": 4,)"
          R"( "encoder_channels": [8, 8, 8], "decoder_channels": [8, 8], "swin_window": 2})"));

  for (const char* name : {"wm-default", "wm-paper-qa", "wm-paper"})
    put("world_model_config", std::string(name) + ".json",
        read_file(model::model_data_dir() / "configs" / (std::string(name) + ".json")));
  // A Hugging Face LLaMA config.json (Llama-3.1-8B's keys, shrunk).
  put("world_model_config", "hf_config.json", std::string(R"({
  "architectures": ["LlamaForCausalLM"], "model_type": "llama", "hidden_size": 64,
  "intermediate_size": 128, "num_hidden_layers": 2, "num_attention_heads": 4,
  "num_key_value_heads": 2, "head_dim": 16, "max_position_embeddings": 512, "vocab_size": 300,
  "rms_norm_eps": 1e-05, "rope_theta": 500000.0, "tie_word_embeddings": false,
  "attention_bias": false, "mlp_bias": false, "bos_token_id": 1, "eos_token_id": 2,
  "rope_scaling": {"rope_type": "llama3", "factor": 8.0, "low_freq_factor": 1.0,
                   "high_freq_factor": 4.0, "original_max_position_embeddings": 256}})"));

  model::TokenCache c;
  c.height = 2;
  c.width = 3;
  c.codebook_size = 512;
  c.tokenizer = "tokenizer-default.safetensors";
  c.tokenizer_step = "42000";
  for (int r = 0; r < 2; ++r) {
    c.scenes.push_back("scene-000" + std::to_string(r));
    c.samples.push_back("tok" + std::to_string(r));
    for (int i = 0; i < 6; ++i) c.codes.push_back((r * 6 + i) * 37 % 511);
  }
  write_token_cache(tmp / "cache", c);
  put("token_cache", "cache_i2.bin",
      read_file(tmp / "cache" / model::kTokenCacheIndex) +
          read_file(tmp / "cache" / model::kTokenCacheArray));
  c.codebook_size = 70000;  // int32 codes
  write_token_cache(tmp / "cache", c);
  put("token_cache", "cache_i4.bin",
      read_file(tmp / "cache" / model::kTokenCacheIndex) +
          read_file(tmp / "cache" / model::kTokenCacheArray));
}

void qa_seeds() {
  put("qa", "questions.json", std::string(R"({"questions": [
  {"sample_token": "a", "question": "How many cars?", "answer": "2", "template_type": "count", "num_hop": 0, "split": "val"},
  {"sample_token": "a", "question": "Any buses?", "answer": "no", "template_type": "exist", "num_hop": 1},
  {"sample_token": "b", "question": "What is it?", "answer": "car", "template_type": "object", "num_hop": 0},
  {"sample_token": "b", "question": "Is it moving?", "answer": true, "template_type": "status", "num_hop": 1},
  {"sample_token": "b", "question": "Same size?", "answer": "yes", "template_type": "comparison", "num_hop": 0}]})"));
  put("qa", "predictions.json", std::string(R"({"predictions": [
  {"sample_token": "a", "question": "How many cars?", "answer": 2},
  {"sample_token": "a", "question": "Any buses?", "answer": " Yes. "}]})"));
  put("qa", "bare_predictions.json",
      std::string(R"([{"sample_token": "b", "question": "What is it?", "answer": "Car"}])"));
}

// The page's messages (studio/messages.h), one of each type and a few the studio must refuse.
void studio_message_seeds() {
  put("studio_messages", "resize.json", std::string(R"({"t":"resize","w":1280,"h":720,"dpr":2})"));
  put("studio_messages", "move.json", std::string(R"({"t":"move","x":640.5,"y":-3})"));
  put("studio_messages", "down.json", std::string(R"({"t":"down","x":10,"y":20,"b":2})"));
  put("studio_messages", "up.json", std::string(R"({"t":"up","x":10,"y":20,"b":0})"));
  put("studio_messages", "wheel.json", std::string(R"({"t":"wheel","dx":0,"dy":-3.5})"));
  put("studio_messages", "key.json",
      std::string(
          R"({"t":"key","code":"ArrowLeft","down":true,"ctrl":false,"shift":true,"alt":false,"meta":false})"));
  put("studio_messages", "text.json", std::string(R"({"t":"text","s":"how many cars? \u00e9"})"));
  put("studio_messages", "leave.json", std::string(R"({"t":"leave"})"));
  put("studio_messages", "bad_range.json", std::string(R"({"t":"resize","w":1e308,"h":-1})"));
  put("studio_messages", "unknown.json", std::string(R"({"t":"paste","s":"x"})"));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR (tests/fuzz/seeds)\n", argv[0]);
    return 2;
  }
  g_out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / ("occ_fuzz_seeds_" + std::to_string(::getpid()));
  try {
    fs::create_directories(tmp);
    npy_seeds();
    npz_seeds(tmp);
    forecast_seeds(tmp);
    dataset_seeds(tmp);
    model_seeds(tmp);
    qa_seeds();
    studio_message_seeds();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    fs::remove_all(tmp);
    return 1;
  }
  fs::remove_all(tmp);
  return 0;
}
