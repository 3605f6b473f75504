// VideoWriter: files decoded back with ffprobe/ffmpeg (codec, pixel format, size, frame count),
// atomic output (interrupted writers leave nothing), clear errors that name the path.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "exports/png.h"
#include "exports/video_writer.h"
#include "error_of.h"
#include "probe.h"
#include "temp_cleanup.h"
#include "scenes/error.h"

namespace fs = std::filesystem;
using namespace occ;
using occ::test::have_tool;
using occ::test::probe_video;

namespace {

[[maybe_unused]] ::testing::Environment* const kCleanup =
    ::testing::AddGlobalTestEnvironment(new occ::test::ScratchCleanup("occ_video_test_"));

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("occ_video_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A frame with a moving square over a gradient: changes every frame, so encoders can't skip.
ImageRGBA test_frame(int w, int h, int n) {
  ImageRGBA img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(x * 255 / w);
      p[1] = uint8_t(y * 255 / h);
      p[2] = 90;
      p[3] = 255;
    }
  const int s = std::min(w, h) / 4, x0 = (n * 7) % (w - s), y0 = (n * 3) % (h - s);
  for (int y = y0; y < y0 + s; ++y)
    for (int x = x0; x < x0 + s; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = 250;
      p[1] = 250;
      p[2] = 250;
    }
  return img;
}

// Only the destination may be in the folder: no temporaries left around.
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

using occ::test::error_of;

}  // namespace

TEST(VideoFormatForPath, ChoosesByExtension) {
  EXPECT_EQ(video_format_for_path("a/b.mp4"), VideoFormat::Mp4);
  EXPECT_EQ(video_format_for_path("a/b.MP4"), VideoFormat::Mp4);
  EXPECT_EQ(video_format_for_path("b.gif"), VideoFormat::Gif);
  EXPECT_EQ(video_format_for_path("frames/"), VideoFormat::PngSequence);
  EXPECT_EQ(video_format_for_path("frames"), VideoFormat::PngSequence);
  EXPECT_FALSE(video_format_for_path("b.avi").has_value());
  EXPECT_FALSE(video_format_for_path("b.png").has_value());
}

TEST(VideoWriter, Mp4IsH264Yuv420pWithAllFramesAndFaststart) {
  if (!VideoWriter::h264_available()) GTEST_SKIP() << "libx264 not in this libavcodec";
  const fs::path dir = fresh_dir("mp4");
  const fs::path out = dir / "clip.mp4";
  VideoWriter w;
  w.open(out, 320, 240, 4, {});
  EXPECT_EQ(w.encoder_name(), "libx264");
  for (int n = 0; n < 12; ++n) w.add_frame(test_frame(320, 240, n));
  EXPECT_FALSE(fs::exists(out)) << "the destination must appear only on close()";
  w.close();
  ASSERT_TRUE(fs::exists(out));
  EXPECT_EQ(entries(dir), std::vector<std::string>{"clip.mp4"});

  // +faststart: the moov atom comes before the media data.
  std::ifstream f(out, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t moov = bytes.find("moov"), mdat = bytes.find("mdat");
  ASSERT_NE(moov, std::string::npos);
  ASSERT_NE(mdat, std::string::npos);
  EXPECT_LT(moov, mdat);

  if (!have_tool("ffprobe")) GTEST_SKIP() << "ffprobe not installed";
  auto p = probe_video(out.string());
  EXPECT_EQ(p["codec_name"], "h264");
  EXPECT_EQ(p["pix_fmt"], "yuv420p");
  EXPECT_EQ(p["width"], "320");
  EXPECT_EQ(p["height"], "240");
  EXPECT_EQ(p["nb_read_frames"], "12");
}

TEST(VideoWriter, Mp4DecodesBackCloseToTheInput) {
  if (!VideoWriter::h264_available()) GTEST_SKIP() << "libx264 not in this libavcodec";
  if (!have_tool("ffmpeg")) GTEST_SKIP() << "ffmpeg not installed";
  const fs::path dir = fresh_dir("mp4_decode");
  VideoOptions opt;
  opt.crf = 12;
  VideoWriter w;
  w.open(dir / "clip.mp4", 256, 192, 2, opt);
  const ImageRGBA first = test_frame(256, 192, 0);
  w.add_frame(first);
  w.add_frame(test_frame(256, 192, 1));
  w.close();
  const fs::path png = dir / "first.png";
  const std::string cmd = "ffmpeg -v error -y -i '" + (dir / "clip.mp4").string() +
                          "' -frames:v 1 -vf scale=in_color_matrix=bt709:in_range=tv:out_range=pc '" +
                          png.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const ImageRGBA back = read_png(png);
  ASSERT_EQ(back.width, 256);
  // Colours survive yuv420p + BT.709 tagging: a mean error of a few levels, no colour shift.
  EXPECT_LT(compare_images(first, back, 255).mean_abs_difference, 4.0);
  EXPECT_TRUE(compare_images(first, back, 24).within(256 * 192 / 50));
}

TEST(VideoWriter, OddSizesArePaddedToEven) {
  if (!VideoWriter::h264_available()) GTEST_SKIP() << "libx264 not in this libavcodec";
  const fs::path dir = fresh_dir("odd");
  VideoWriter w;
  w.open(dir / "odd.mp4", 321, 241, 2, {});
  for (int n = 0; n < 3; ++n) w.add_frame(test_frame(321, 241, n));
  w.close();
  if (!have_tool("ffprobe")) GTEST_SKIP() << "ffprobe not installed";
  auto p = probe_video((dir / "odd.mp4").string());
  EXPECT_EQ(p["width"], "322");
  EXPECT_EQ(p["height"], "242");
  EXPECT_EQ(p["nb_read_frames"], "3");
}

TEST(VideoWriter, GifHasEveryFrameAndExactColours) {
  const fs::path dir = fresh_dir("gif");
  const fs::path out = dir / "anim.gif";
  VideoWriter w;
  w.open(out, 160, 120, 2, {});
  // Flat colours (as voxel renders mostly are): fewer than 256, so they must come back exactly.
  std::vector<ImageRGBA> frames;
  for (int n = 0; n < 5; ++n) {
    ImageRGBA f(160, 120, 0x204060ff);
    for (int y = 20; y < 60; ++y)
      for (int x = 10 + 10 * n; x < 50 + 10 * n; ++x) {
        uint8_t* p = f.at(x, y);
        p[0] = 230, p[1] = 25 + 40 * n, p[2] = 75;
      }
    frames.push_back(f);
    w.add_frame(f);
  }
  EXPECT_EQ(w.encoder_name(), "gif");
  w.close();
  std::ifstream f(out, std::ios::binary);
  char magic[6];
  f.read(magic, 6);
  EXPECT_EQ(std::string(magic, 6), "GIF89a");
  if (!have_tool("ffprobe")) GTEST_SKIP() << "ffprobe not installed";
  auto p = probe_video(out.string());
  EXPECT_EQ(p["codec_name"], "gif");
  EXPECT_EQ(p["nb_read_frames"], "5");
  EXPECT_EQ(p["width"], "160");

  // Frame 3 decoded back is the input, pixel for pixel.
  const std::string cmd = "ffmpeg -v error -y -i '" + out.string() +
                          "' -vf 'select=eq(n\\,3)' -frames:v 1 '" + (dir / "f3.png").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const ImageRGBA back = read_png(dir / "f3.png");
  EXPECT_TRUE(compare_images(frames[3], back, 0).within(0));
}

TEST(VideoWriter, PngSequenceWritesNumberedFramesAndReplacesAnEarlierOne) {
  const fs::path dir = fresh_dir("pngseq");
  const fs::path out = dir / "frames";
  for (int run = 0; run < 2; ++run) {
    const int count = run == 0 ? 7 : 4;
    VideoWriter w;
    w.open(out.string() + "/", 64, 48, 2, {});
    for (int n = 0; n < count; ++n) w.add_frame(test_frame(64, 48, n));
    EXPECT_FALSE(fs::exists(out / "frame_00000.png") && run == 0);
    w.close();
    EXPECT_EQ(entries(out).size(), size_t(count)) << "run " << run;
    EXPECT_EQ(entries(dir), std::vector<std::string>{"frames"});
  }
  const ImageRGBA back = read_png(out / "frame_00002.png");
  EXPECT_TRUE(compare_images(test_frame(64, 48, 2), back, 0).within(0));
}

TEST(VideoWriter, PngSequenceRefusesAFolderWithOtherFiles) {
  const fs::path dir = fresh_dir("pngseq_other");
  fs::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "keep me";
  VideoWriter w;
  const std::string err = error_of([&] { w.open(dir / "mine", 64, 48, 2, {}); });
  EXPECT_NE(err.find((dir / "mine").string()), std::string::npos) << err;
  EXPECT_NE(err.find("notes.txt"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(dir / "mine" / "notes.txt"));
}

TEST(VideoWriter, InterruptedWriterLeavesNoFileAndKeepsThePreviousOne) {
  for (const char* name : {"cut.mp4", "cut.gif", "cut_frames"}) {
    const fs::path dir = fresh_dir(std::string("interrupt_") + name);
    const fs::path out = dir / name;
    {
      VideoWriter w;
      w.open(out, 128, 96, 2, {});
      for (int n = 0; n < 3; ++n) w.add_frame(test_frame(128, 96, n));
      // destroyed without close(): the export was interrupted
    }
    EXPECT_TRUE(entries(dir).empty()) << name << ": left " << entries(dir).size() << " entries";

    // With an earlier export present, an interrupted one leaves it untouched.
    {
      VideoWriter w;
      w.open(out, 128, 96, 2, {});
      w.add_frame(test_frame(128, 96, 0));
      w.close();
    }
    const auto before = fs::is_directory(out) ? entries(out).size() : fs::file_size(out);
    {
      VideoWriter w;
      w.open(out, 128, 96, 2, {});
      for (int n = 0; n < 5; ++n) w.add_frame(test_frame(128, 96, n));
      w.abort();
    }
    const auto after = fs::is_directory(out) ? entries(out).size() : fs::file_size(out);
    EXPECT_EQ(before, after) << name;
    EXPECT_EQ(entries(dir).size(), 1u) << name;
  }
}

TEST(VideoWriter, UnwritablePathIsAClearErrorNamingIt) {
  const fs::path dir = fresh_dir("unwritable");
  std::ofstream(dir / "plainfile") << "x";  // a file where a folder is needed
  const fs::path bad = dir / "plainfile" / "sub" / "out.mp4";
  VideoWriter w;
  const std::string err = error_of([&] { w.open(bad, 64, 48, 2, {}); });
  EXPECT_NE(err.find(bad.string()), std::string::npos) << err;
  EXPECT_FALSE(w.is_open());
  const std::string gif_err = error_of([&] { w.open(dir / "plainfile" / "a.gif", 64, 48, 2, {}); });
  EXPECT_NE(gif_err.find("plainfile"), std::string::npos) << gif_err;
}

TEST(VideoWriter, BadArgumentsAreErrors) {
  const fs::path dir = fresh_dir("bad_args");
  VideoWriter w;
  EXPECT_NE(error_of([&] { w.open(dir / "a.avi", 64, 48, 2, {}); }).find(".avi"), std::string::npos);
  EXPECT_NE(error_of([&] { w.open(dir / "a.mp4", 1, 48, 2, {}); }).find("size"), std::string::npos);
  EXPECT_NE(error_of([&] { w.open(dir / "a.mp4", 64, 48, 0, {}); }).find("frame rate"),
            std::string::npos);
  VideoOptions bad_crf;
  bad_crf.crf = 60;
  EXPECT_NE(error_of([&] { w.open(dir / "a.mp4", 64, 48, 2, bad_crf); }).find("crf"),
            std::string::npos);

  // A frame of the wrong size: an error naming both sizes, and the output is dropped.
  w.open(dir / "b.mp4", 64, 48, 2, {});
  const std::string err = error_of([&] { w.add_frame(test_frame(32, 48, 0)); });
  EXPECT_NE(err.find("32x48"), std::string::npos) << err;
  EXPECT_NE(err.find("64x48"), std::string::npos) << err;
  EXPECT_FALSE(w.is_open());

  // close() with no frames: an error, and no empty file.
  VideoWriter empty;
  empty.open(dir / "c.gif", 64, 48, 2, {});
  EXPECT_NE(error_of([&] { empty.close(); }).find("no frames"), std::string::npos);
  EXPECT_TRUE(entries(dir).empty());
}

TEST(VideoWriter, MissingH264EncoderFallsBackToMpeg4OrSaysHowToFixIt) {
  const fs::path dir = fresh_dir("fallback");
  VideoOptions opt;
  opt.h264_encoder = "no-such-h264-encoder";
  std::string warning;
  opt.on_warning = [&](const std::string& w) { warning = w; };
  VideoWriter w;
  w.open(dir / "fb.mp4", 96, 64, 2, opt);
  EXPECT_EQ(w.encoder_name(), "mpeg4");
  EXPECT_NE(warning.find("no-such-h264-encoder"), std::string::npos) << warning;
  EXPECT_NE(warning.find("mpeg4"), std::string::npos) << warning;
  for (int n = 0; n < 4; ++n) w.add_frame(test_frame(96, 64, n));
  w.close();
  if (have_tool("ffprobe")) {
    auto p = probe_video((dir / "fb.mp4").string());
    EXPECT_EQ(p["codec_name"], "mpeg4");
    EXPECT_EQ(p["nb_read_frames"], "4");
  }

  opt.allow_fallback = false;
  VideoWriter strict;
  const std::string err = error_of([&] { strict.open(dir / "strict.mp4", 96, 64, 2, opt); });
  EXPECT_NE(err.find("strict.mp4"), std::string::npos) << err;
  EXPECT_NE(err.find("no-such-h264-encoder"), std::string::npos) << err;
  EXPECT_NE(err.find(".gif"), std::string::npos) << "the error names the alternatives: " << err;
}

// Resident memory (KiB) from /proc/self/statm.
static long rss_kib() {
  long pages = 0, resident = 0;
  std::ifstream("/proc/self/statm") >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

TEST(VideoWriter, MemoryStaysFlatWhileStreaming) {
  if (!VideoWriter::h264_available()) GTEST_SKIP() << "libx264 not in this libavcodec";
  const fs::path dir = fresh_dir("flat");
  VideoOptions opt;
  opt.preset = "ultrafast";
  VideoWriter w;
  w.open(dir / "long.mp4", 640, 360, 30, opt);
  std::vector<ImageRGBA> frames;
  for (int n = 0; n < 8; ++n) frames.push_back(test_frame(640, 360, n * 5));
  for (int n = 0; n < 60; ++n) w.add_frame(frames[size_t(n) % frames.size()]);
  const long warm = rss_kib();
  for (int n = 0; n < 300; ++n) w.add_frame(frames[size_t(n) % frames.size()]);
  const long later = rss_kib();
  w.close();
  // 300 more frames are 265 MiB of RGBA; a streaming writer grows by far less than one frame's
  // worth per frame (allow 16 MiB for allocator noise).
  EXPECT_LT(later - warm, 16 * 1024) << "RSS grew from " << warm << " KiB to " << later << " KiB";
}

namespace {

// The frame as B, G, R, A rows of `stride` bytes (Canvas::raster_pixels' layout), padding
// filled with garbage that must not show.
std::vector<uint8_t> as_bgra(const ImageRGBA& img, int stride) {
  std::vector<uint8_t> bytes(size_t(stride) * size_t(img.height), 0xAB);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      uint8_t* q = bytes.data() + size_t(y) * size_t(stride) + 4 * size_t(x);
      q[0] = p[2];
      q[1] = p[1];
      q[2] = p[0];
      q[3] = p[3];
    }
  return bytes;
}

std::string decoded_md5(const fs::path& video) {
  const std::string cmd = "ffmpeg -v error -i '" + video.string() + "' -f framemd5 - | grep -v '^#'";
  std::string out;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  ::pclose(pipe);
  return out;
}

}  // namespace

TEST(VideoWriter, BgraFramesEncodeLikeTheSameRgbaFrames) {
  if (!VideoWriter::h264_available()) GTEST_SKIP() << "libx264 not in this libavcodec";
  if (!have_tool("ffmpeg")) GTEST_SKIP() << "ffmpeg not installed";
  const fs::path dir = fresh_dir("mp4_bgra");
  VideoOptions opt;
  opt.threads = 1;  // one thread: the two encodes are then deterministic to compare
  for (const char* name : {"rgba.mp4", "bgra.mp4"}) {
    VideoWriter w;
    w.open(dir / name, 256, 192, 4, opt);
    for (int n = 0; n < 6; ++n) {
      const ImageRGBA frame = test_frame(256, 192, n);
      if (std::string(name) == "rgba.mp4") {
        w.add_frame(frame);
      } else {
        const int stride = 256 * 4 + 64;
        const std::vector<uint8_t> bytes = as_bgra(frame, stride);
        w.add_frame(FrameBgra{bytes.data(), 256, 192, stride});
      }
    }
    w.close();
  }
  const std::string rgba = decoded_md5(dir / "rgba.mp4");
  EXPECT_EQ(std::count(rgba.begin(), rgba.end(), '\n'), 6);
  EXPECT_EQ(decoded_md5(dir / "bgra.mp4"), rgba);
}

TEST(VideoWriter, BgraFramesToPngAreConvertedExactly) {
  const fs::path dir = fresh_dir("png_bgra");
  const ImageRGBA frame = test_frame(64, 48, 3);
  const std::vector<uint8_t> bytes = as_bgra(frame, 64 * 4 + 12);
  VideoWriter w;
  w.open((dir / "frames").string() + "/", 64, 48, 2, {});
  w.add_frame(FrameBgra{bytes.data(), 64, 48, 64 * 4 + 12});
  w.close();
  EXPECT_TRUE(compare_images(frame, read_png(dir / "frames" / "frame_00000.png"), 0).within(0));
}

TEST(VideoWriter, BgraFrameOfTheWrongSizeNamesThePathAndLeavesNothing) {
  const fs::path dir = fresh_dir("bgra_size");
  const std::vector<uint8_t> bytes(64 * 4 * 40);
  VideoWriter w;
  w.open(dir / "clip.gif", 64, 48, 2, {});
  const std::string e = error_of([&] { w.add_frame(FrameBgra{bytes.data(), 64, 40, 64 * 4}); });
  EXPECT_NE(e.find("clip.gif"), std::string::npos) << e;
  EXPECT_NE(e.find("64x40"), std::string::npos) << e;
  EXPECT_FALSE(w.is_open());
  EXPECT_TRUE(entries(dir).empty());
}
