// numpy interoperability, checked against Debian's python3-numpy (label "python"; skipped when
// /usr/bin/python3 or numpy is absent): numpy loads what we write unchanged, we read what numpy
// writes byte for byte, and the info-pickle converter produces a dataset we read.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

#define REQUIRE_NUMPY()                                 \
  const std::string python = test::python_with_numpy(); \
  if (python.empty()) GTEST_SKIP() << "/usr/bin/python3 with numpy not available";

using test::PyResult;
using test::run_python;

TEST(NumpyInterop, NumpyLoadsWhatWeWrite) {
  REQUIRE_NUMPY();
  test::TempDir dir;
  // A labels.npz with a known pattern and both masks.
  OccupancyGrid g = OccupancyGrid::empty();
  g.mask_lidar.assign(g.spec.count(), 0);
  g.mask_camera.assign(g.spec.count(), 0);
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j)
      for (int k = 0; k < 16; ++k) {
        size_t n = g.spec.index(i, j, k);
        g.semantics[n] = uint8_t((i * 7 + j * 3 + k) % 18);
        g.mask_lidar[n] = uint8_t((i + k) % 2);
        g.mask_camera[n] = uint8_t(j % 3 == 0);
      }
  write_labels_npz(dir.path() / "labels.npz", g);
  // Plain .npy files of other dtypes and shapes.
  NpyArray f8{"<f8", {2, 3}, false, {}};
  for (int v = 0; v < 6; ++v) {
    double d = v * 0.25 - 1;
    auto* p = reinterpret_cast<const uint8_t*>(&d);
    f8.data.insert(f8.data.end(), p, p + 8);
  }
  write_npy(dir.path() / "f8.npy", f8);
  write_npy(dir.path() / "scalar.npy", NpyArray{"<i4", {}, false, {42, 0, 0, 0}});
  write_npy(dir.path() / "fortran.npy", NpyArray{"|u1", {2, 3}, true, {1, 2, 3, 4, 5, 6}});
  write_npz(dir.path() / "stored.npz", {{"a", make_u8_array({3}, {7, 8, 9})}}, false);

  const char* script = R"PY(
import sys, numpy as np, zipfile
d = sys.argv[1]
z = np.load(d + '/labels.npz')
assert sorted(z.files) == ['mask_camera', 'mask_lidar', 'semantics'], z.files
i, j, k = np.meshgrid(np.arange(200), np.arange(200), np.arange(16), indexing='ij')
for name, want in [('semantics', (i * 7 + j * 3 + k) % 18), ('mask_lidar', (i + k) % 2),
                   ('mask_camera', (j % 3 == 0))]:
    a = z[name]
    assert a.dtype == np.uint8 and a.shape == (200, 200, 16) and a.flags['C_CONTIGUOUS'], name
    assert np.array_equal(a, want.astype(np.uint8)), name
info = zipfile.ZipFile(d + '/labels.npz').infolist()
assert all(m.compress_type == zipfile.ZIP_DEFLATED for m in info)
assert all(m.date_time == (1980, 1, 1, 0, 0, 0) for m in info), [m.date_time for m in info]
assert zipfile.ZipFile(d + '/labels.npz').testzip() is None  # every CRC checks out
assert zipfile.ZipFile(d + '/stored.npz').infolist()[0].compress_type == zipfile.ZIP_STORED
assert np.load(d + '/stored.npz')['a'].tolist() == [7, 8, 9]
a = np.load(d + '/f8.npy')
assert a.dtype == np.float64 and a.shape == (2, 3) and a.tolist() == [[-1, -0.75, -0.5], [-0.25, 0, 0.25]]
s = np.load(d + '/scalar.npy')
assert s.shape == () and s.dtype == np.int32 and int(s) == 42
f = np.load(d + '/fortran.npy')
assert f.flags['F_CONTIGUOUS'] and f.tolist() == [[1, 3, 5], [2, 4, 6]], f.tolist()
print('ok')
)PY";
  PyResult r = run_python(python, dir.path(), "check.py", script, dir.path().string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
}

TEST(NumpyInterop, WeReadWhatNumpyWritesByteForByte) {
  REQUIRE_NUMPY();
  test::TempDir dir;
  // numpy writes each array with np.save (and explicit format versions), np.savez and
  // np.savez_compressed, plus the raw bytes numpy sees (tobytes in storage order).
  const char* script = R"PY(
import sys, numpy as np
d = sys.argv[1]
rng = np.random.default_rng(3)
arrays = {
    'u1': rng.integers(0, 18, (200, 200, 16)).astype(np.uint8),
    'f4': rng.standard_normal((7, 5)).astype('<f4'),
    'f8be': rng.standard_normal(9).astype('>f8'),
    'i8s': np.array(-5, dtype='<i8'),
    'b1': rng.integers(0, 2, (4, 4)).astype(bool),
    'fortran': np.asfortranarray(rng.integers(0, 100, (3, 4, 5)).astype('<i2')),
    'empty': np.zeros((0, 3), dtype='<u2'),
}
for name, a in arrays.items():
    np.save(d + '/' + name + '.npy', a)
    open(d + '/' + name + '.raw', 'wb').write(a.tobytes(order='A'))
for v in (1, 2, 3):
    with open(d + '/v%d.npy' % v, 'wb') as f:
        np.lib.format.write_array(f, arrays['f4'], version=(v, 0))
np.savez(d + '/stored.npz', **arrays)
np.savez_compressed(d + '/deflated.npz', **arrays)
print('ok')
)PY";
  PyResult r = run_python(python, dir.path(), "write.py", script, dir.path().string());
  ASSERT_EQ(r.status, 0) << r.output;

  const std::map<std::string, std::pair<std::string, std::vector<size_t>>> expected = {
      {"u1", {"|u1", {200, 200, 16}}}, {"f4", {"<f4", {7, 5}}},
      {"f8be", {">f8", {9}}},          {"i8s", {"<i8", {}}},
      {"b1", {"|b1", {4, 4}}},         {"fortran", {"<i2", {3, 4, 5}}},
      {"empty", {"<u2", {0, 3}}}};
  auto stored = read_npz(dir.path() / "stored.npz");
  auto deflated = read_npz(dir.path() / "deflated.npz");
  for (const auto& [name, want] : expected) {
    SCOPED_TRACE(name);
    std::string raw = read_file(dir.path() / (name + ".raw"));
    std::string file = read_file(dir.path() / (name + ".npy"));
    NpyArray a = read_npy(dir.path() / (name + ".npy"));
    EXPECT_EQ(a.descr, want.first);
    EXPECT_EQ(a.shape, want.second);
    EXPECT_EQ(a.fortran_order, name == "fortran");
    EXPECT_EQ(std::string(a.data.begin(), a.data.end()), raw);
    // And our serialisation of it is numpy's file, byte for byte.
    std::vector<uint8_t> ours = serialize_npy(a);
    EXPECT_EQ(std::string(ours.begin(), ours.end()), file);
    for (auto* npz : {&stored, &deflated}) {
      ASSERT_TRUE(npz->count(name));
      EXPECT_EQ(std::string((*npz)[name].data.begin(), (*npz)[name].data.end()), raw);
      EXPECT_EQ((*npz)[name].shape, want.second);
    }
  }
  std::string f4raw = read_file(dir.path() / "f4.raw");
  for (int v : {1, 2, 3}) {
    SCOPED_TRACE(v);
    NpyArray a = read_npy(dir.path() / ("v" + std::to_string(v) + ".npy"));
    EXPECT_EQ(std::string(a.data.begin(), a.data.end()), f4raw);
    EXPECT_EQ(a.shape, (std::vector<size_t>{7, 5}));
  }
}

TEST(NumpyInterop, ZipWithBadMembers) {
  REQUIRE_NUMPY();
  test::TempDir dir;
  const char* script = R"PY(
import sys, zipfile, numpy as np, io
d = sys.argv[1]
with zipfile.ZipFile(d + '/garbage_member.npz', 'w') as z:
    z.writestr('semantics.npy', b'not an array at all')
with zipfile.ZipFile(d + '/only_readme.npz', 'w') as z:
    z.writestr('README.txt', b'hello')
buf = io.BytesIO(); np.save(buf, np.zeros((200, 200, 16), np.uint8))
with zipfile.ZipFile(d + '/cut_member.npz', 'w') as z:
    z.writestr('semantics.npy', buf.getvalue()[:100000])
)PY";
  PyResult r = run_python(python, dir.path(), "zips.py", script, dir.path().string());
  ASSERT_EQ(r.status, 0) << r.output;
  auto expect = [&](const std::string& file, const std::string& fragment) {
    try {
      read_labels_npz(dir.path() / file);
      ADD_FAILURE() << file << ": expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect("garbage_member.npz", "semantics.npy");
  expect("garbage_member.npz", "magic");
  expect("only_readme.npz", "missing member semantics.npy");
  expect("cut_member.npz", "truncated .npy data");
}

// A small VAD-style pickle, as the test writes it, through scripts/convert_nuscenes_infos.py.
TEST(NumpyInterop, ConvertInfoPickle) {
  REQUIRE_NUMPY();
  test::TempDir dir;
  const char* script = R"PY(
import sys, pickle, collections, numpy as np
d = sys.argv[1]
def sample(scene, i, token):
    return collections.OrderedDict(
        token=token, scene_token='st-' + scene, scene_name=scene,
        timestamp=np.int64(1533151603547590 + 500000 * i),
        ego2global_translation=[411.3 + i, 1180.9, 0.0],
        ego2global_rotation=[0.5720, -0.0016, 0.0114, -0.8201],
        lidar2ego_translation=[0.985793, 0.0, 1.84019],
        lidar2ego_rotation=[0.706749, -0.0153, 0.0173, -0.7070],
        gt_ego_fut_trajs=np.tile(np.array([[0.1, 4.0]], dtype=np.float64), (6, 1)),
        gt_ego_fut_masks=np.ones(6, dtype=np.float32),
        gt_ego_fut_cmd=np.array([0, 0, 1], dtype=np.float32),
        gt_boxes=np.array([[2.0, 12.0, -1.0, 1.9, 4.6, 1.7, -np.pi],
                           [np.nan if scene == 'scene-bad' else -3.0, 1.0, -1.2, 0.6, 0.7, 1.8, 0.3]]),
        gt_names=np.array(['car', 'pedestrian']),
        gt_velocity=np.array([[0.0, 8.0], [0.5, 0.0]]),
        gt_agent_fut_trajs=np.zeros((2, 12)), gt_agent_fut_masks=np.ones((2, 6)),
        gt_ins_tokens=np.array(['i0', 'i1']), num_lidar_pts=np.array([30, 4]),
        can_bus=np.concatenate([np.zeros(13), [6.0, 8.0, 0.0], np.zeros(2)]))
# Samples out of time order on purpose; the converter sorts them.
train = {'infos': [sample('scene-0001', 1, 'a1'), sample('scene-0001', 0, 'a0'),
                   sample('scene-0002', 0, 'b0')], 'metadata': {'version': 'v1.0-trainval'}}
val = {'infos': {'scene-0003': [sample('scene-0003', 0, 'c0'), sample('scene-0003', 1, 'c1')]}}
bad = {'infos': [sample('scene-bad', 0, 'x0')]}
for name, obj, proto in [('train', train, 4), ('val', val, 2), ('bad', bad, 5)]:
    pickle.dump(obj, open(d + '/' + name + '.pkl', 'wb'), protocol=proto)

class Evil:
    def __reduce__(self):
        import os
        return (os.system, ('touch ' + d + '/pwned',))
pickle.dump({'infos': [Evil()]}, open(d + '/evil.pkl', 'wb'))
)PY";
  PyResult r = run_python(python, dir.path(), "make_pickles.py", script, dir.path().string());
  ASSERT_EQ(r.status, 0) << r.output;

  const std::string converter = std::string(OCC_SOURCE_DIR) + "/scripts/convert_nuscenes_infos.py";
  const fs::path root = dir.path() / "occ3d";
  std::string cmd =
      python + " " + converter + " --split train=" + (dir.path() / "train.pkl").string() +
      " --split val=" + (dir.path() / "val.pkl").string() + " -o " +
      (root / kDatasetInfoFile).string() + " >" + (dir.path() / "conv.out").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(dir.path() / "conv.out");
  EXPECT_NE(read_file(dir.path() / "conv.out").find("3 scenes, 5 frames"), std::string::npos)
      << read_file(dir.path() / "conv.out");

  // gts/ for the converted infos; then the dataset reads like a generated one.
  for (auto [scene, token] : {std::pair{"scene-0001", "a0"},
                              {"scene-0001", "a1"},
                              {"scene-0002", "b0"},
                              {"scene-0003", "c0"},
                              {"scene-0003", "c1"}})
    write_labels_npz(root / "gts" / scene / token / "labels.npz", OccupancyGrid::empty());
  Dataset ds = read_dataset(root);
  ASSERT_EQ(ds.scenes.size(), 3u);
  EXPECT_EQ(ds.splits.at("train"), (std::vector<std::string>{"scene-0001", "scene-0002"}));
  EXPECT_EQ(ds.splits.at("val"), (std::vector<std::string>{"scene-0003"}));
  const Scene* s1 = ds.find_scene("scene-0001");
  ASSERT_TRUE(s1);
  ASSERT_EQ(s1->frames.size(), 2u);
  EXPECT_EQ(s1->frames[0].token, "a0");
  EXPECT_NEAR(s1->frames[1].timestamp, 0.5, 1e-9);
  const Frame& f = s1->frames[0];
  EXPECT_EQ(f.command, DrivingCommand::GoStraight);
  EXPECT_NEAR(f.ego_speed, 10.0, 1e-9);
  // 4 m forward per step in the LiDAR frame (y) is about 4 m along ego x.
  EXPECT_NEAR(f.ego_future.points[5].x(), 24.0, 0.1);
  EXPECT_NEAR(f.ego_future.points[5].y(), -0.6, 0.1);
  ASSERT_EQ(f.agents.size(), 2u);
  EXPECT_EQ(f.agents[0].category, AgentCategory::Car);
  EXPECT_NEAR(f.agents[0].center_ego.x(), 12.0 + 0.9858, 0.1);
  EXPECT_NEAR(f.agents[0].center_ego.y(), -2.0, 0.1);
  EXPECT_NEAR(f.agents[0].velocity_ego.x(), 8.0, 0.05);
  EXPECT_NEAR(f.agents[0].size.x(), 4.6, 1e-9);
  EXPECT_EQ(f.agents[1].category, AgentCategory::Pedestrian);
  EXPECT_EQ(f.agents[0].track_id, s1->frames[1].agents[0].track_id);

  // NaN in the pickle becomes null; in a box centre it is rejected by name when the dataset is
  // read (an unknown velocity is not: test_real_infos.cpp).
  const fs::path bad_root = dir.path() / "bad";
  cmd = python + " " + converter + " --split train=" + (dir.path() / "bad.pkl").string() + " -o " +
        (bad_root / kDatasetInfoFile).string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  write_labels_npz(bad_root / "gts" / "scene-bad" / "x0" / "labels.npz", OccupancyGrid::empty());
  try {
    read_dataset(bad_root);
    ADD_FAILURE() << "NaN box centre accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gt_boxes is NaN"), std::string::npos) << e.what();
  }

  // The restricted unpickler refuses anything but numpy and plain containers.
  cmd = python + " " + converter + " --split train=" + (dir.path() / "evil.pkl").string() + " -o " +
        (dir.path() / "evil" / kDatasetInfoFile).string() + " >" +
        (dir.path() / "evil.out").string() + " 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  std::string out = read_file(dir.path() / "evil.out");
  EXPECT_NE(out.find("refusing to load global"), std::string::npos) << out;
  EXPECT_NE(out.find("evil.pkl"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.path() / "pwned"));
  EXPECT_FALSE(fs::exists(dir.path() / "evil" / kDatasetInfoFile));
}

}  // namespace
}  // namespace occ
