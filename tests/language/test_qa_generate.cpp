// The question generator on generated scenes: determinism, the answer vocabulary, the balancing
// rule, and every answer recomputed from its "program" by an independent brute-force evaluator
// that reads the written JSON and the frames' agents (not the library's answer_program).
#include <cmath>
#include <map>
#include <optional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/qa_metrics.h"
#include "language/qa_generate.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/generator.h"
#include "test_util.h"

namespace occ::language {
namespace {

using nlohmann::json;

Dataset generated(int scenes, uint64_t seed) {
  GeneratorOptions g;
  g.scenes = scenes;
  g.frames = 12;
  g.seed = seed;
  g.threads = 2;
  g.lidar_mask = g.camera_mask = false;
  Dataset d;
  for (int i = 0; i < scenes; ++i) {
    d.scenes.push_back(generate_scene(g, i).scene);
    d.splits[i == 0 ? "val" : "train"].push_back(d.scenes.back().name);
  }
  return d;
}

const Dataset& dataset() {
  static const Dataset d = generated(3, 5);
  return d;
}

// --- The independent evaluator: strings in, strings out. --------------------------------------

struct Obj {
  std::string cls, status;  // answer-vocabulary words; status "" = unknown
  double x, y;
};

std::string word(AgentCategory c) {
  std::string s(category_name(c));
  for (char& ch : s)
    if (ch == '_') ch = ' ';
  return s;
}

std::vector<Obj> objects_of(const Frame& f) {
  std::vector<Obj> out;
  for (const AgentBox& a : f.agents) {
    const Eigen::Vector3d& c = a.center_ego;
    if (c.x() < -40 || c.x() >= 40 || c.y() < -40 || c.y() >= 40 || c.z() < -1 || c.z() >= 5.4)
      continue;
    out.push_back({word(a.category), std::string(status_name(a.status)), c.x(), c.y()});
  }
  return out;
}

std::string sector(double fx, double fy, double tx, double ty) {
  double deg = std::atan2(ty - fy, tx - fx) * 180 / M_PI;
  if (deg < 0) deg += 360;
  static const char* names[] = {"front", "front left", "back left",
                                "back",  "back right", "front right"};
  if (deg >= 330 || deg < 30) return "front";
  return names[int((deg - 30) / 60) + 1];
}

bool match(const Obj& o, const json& f) {
  if (!f["class"].is_null() && o.cls != f["class"].get<std::string>()) return false;
  return f["status"].is_null() || o.status == f["status"].get<std::string>();
}

std::vector<size_t> matching(const std::vector<Obj>& objs, const std::vector<size_t>& among,
                             const json& f) {
  std::vector<size_t> r;
  for (size_t i : among)
    if (match(objs[i], f)) r.push_back(i);
  return r;
}

std::string recompute(const json& p, const std::vector<Obj>& objs) {
  std::vector<size_t> all(objs.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<size_t> cand = all;
  if (p["hop"] == 1) {
    double fx = 0, fy = 0;
    long ref = -1;
    if (!p["referent"].is_string()) {
      const auto r = matching(objs, all, p["referent"]);
      if (r.size() != 1) return "<referent not unique>";
      ref = long(r[0]);
      fx = objs[r[0]].x;
      fy = objs[r[0]].y;
    }
    cand.clear();
    for (size_t i : all)
      if (long(i) != ref && sector(fx, fy, objs[i].x, objs[i].y) == p["relation"])
        cand.push_back(i);
  }
  const auto targets = matching(objs, cand, p["target"]);
  const std::string type = p["type"];
  if (type == "exist") return targets.empty() ? "no" : "yes";
  if (type == "count") return std::to_string(targets.size());
  if (targets.size() != 1) return "<target not unique>";
  const Obj& t = objs[targets[0]];
  if (type == "object") return t.cls;
  if (type == "status") return t.status;
  const auto other = matching(objs, all, p["other"]);
  if (other.size() != 1 || other[0] == targets[0]) return "<other not unique>";
  const Obj& o = objs[other[0]];
  return (p["attribute"] == "class" ? t.cls == o.cls : t.status == o.status) ? "yes" : "no";
}

// --- Tests ------------------------------------------------------------------------------------

TEST(QaGenerate, AnswersRecomputeFromTheirProgramsIndependently) {
  test::LanguageTempDir dir;
  QaGenerateOptions o;
  o.seed = 3;
  const QaSet set = generate_questions(dataset(), o, "gen");
  ASSERT_GT(set.questions.size(), 100u);
  write_questions(dir.path() / "qa.json", set, o);
  const json j = json::parse(read_file(dir.path() / "qa.json"));
  std::map<std::string, const Frame*> frames;
  for (const Scene& s : dataset().scenes)
    for (const Frame& f : s.frames) frames[f.token] = &f;
  std::map<std::string, int> by_type_hop;
  for (const json& q : j["questions"]) {
    const Frame* f = frames.at(q["sample_token"].get<std::string>());
    const json& p = q["program"];
    EXPECT_EQ(p["type"], q["template_type"]);
    EXPECT_EQ(p["hop"], q["num_hop"]);
    EXPECT_EQ(recompute(p, objects_of(*f)), q["answer"].get<std::string>())
        << q["question"] << " " << p.dump();
    EXPECT_TRUE(in_answer_vocabulary(q["answer"])) << q["answer"];
    ++by_type_hop[q["template_type"].get<std::string>() + std::to_string(q["num_hop"].get<int>())];
    // Never an impossible pair in any filter.
    for (const char* k : {"target", "referent", "other"}) {
      if (!p[k].is_object() || p[k]["class"].is_null() || p[k]["status"].is_null()) continue;
      EXPECT_TRUE(status_possible(*parse_category(p[k]["class"].get<std::string>()),
                                  *parse_status(p[k]["status"].get<std::string>())))
          << p.dump();
    }
  }
  for (const char* t : {"exist", "count", "object", "status", "comparison"})
    for (int h = 0; h < 2; ++h) EXPECT_GT(by_type_hop[t + std::to_string(h)], 0) << t << h;
  // The file reads back as NuScenes-QA questions.
  const auto read = read_qa_questions(dir.path() / "qa.json");
  EXPECT_EQ(read.size(), set.questions.size());
}

TEST(QaGenerate, DeterministicForASeed) {
  QaGenerateOptions o;
  o.seed = 11;
  const QaSet a = generate_questions(dataset(), o, "gen");
  const QaSet b = generate_questions(dataset(), o, "gen");
  ASSERT_EQ(a.questions.size(), b.questions.size());
  for (size_t i = 0; i < a.questions.size(); ++i) {
    EXPECT_EQ(a.questions[i].question.question, b.questions[i].question.question);
    EXPECT_EQ(a.questions[i].question.answer, b.questions[i].question.answer);
  }
  o.seed = 12;
  const QaSet c = generate_questions(dataset(), o, "gen");
  size_t same = 0;
  for (size_t i = 0; i < std::min(a.questions.size(), c.questions.size()); ++i)
    same += a.questions[i].question.question == c.questions[i].question.question;
  EXPECT_LT(same, a.questions.size() / 2);
}

TEST(QaGenerate, NoAnswerExceedsItsTypesShareWithinASplit) {
  QaGenerateOptions o;
  o.seed = 1;
  const QaSet set = generate_questions(dataset(), o, "gen");
  std::map<std::string, std::array<std::map<std::string, size_t>, kNumQaTypes>> counts;
  for (const auto& g : set.questions)
    ++counts[g.question.split][size_t(g.question.type)][g.question.answer];
  for (const auto& [split, types] : counts) {
    for (int t = 0; t < kNumQaTypes; ++t) {
      size_t total = 0, top = 0;
      for (const auto& [a, n] : types[size_t(t)]) total += n, top = std::max(top, n);
      if (!total) continue;
      const double cap =
          std::max(kMaxAnswerShare[size_t(t)], 1.0 / double(types[size_t(t)].size()));
      EXPECT_LE(double(top), cap * double(total) + 1e-9) << split << " " << t;
      EXPECT_GE(types[size_t(t)].size(), 2u);  // a type is never a single answer
    }
  }
  // Yes/no types are exactly balanced.
  for (const auto& [split, types] : counts) {
    const auto& e = types[size_t(QaType::Exist)];
    if (!e.empty()) {
      EXPECT_EQ(e.at("yes"), e.at("no")) << split;
    }
  }
  // Baselines: the majority share per type, pooled overall.
  const QaStats& s = set.stats;
  EXPECT_NEAR(s.majority_baseline(QaType::Exist), 0.5, 0.02);
  EXPECT_LE(s.majority_baseline(QaType::Count), 0.25 + 0.02);
  EXPECT_GT(s.majority_baseline(), 0.0);
  EXPECT_LT(s.majority_baseline(), 0.5);
  EXPECT_EQ(s.total(), set.questions.size());
  EXPECT_LE(s.total(), s.before_balancing);
}

TEST(QaGenerate, SplitsFollowTheDatasetAndBadSplitsAreErrors) {
  QaGenerateOptions o;
  o.splits = {"val"};
  const QaSet set = generate_questions(dataset(), o, "D/occ_infos.json");
  ASSERT_FALSE(set.questions.empty());
  for (const auto& g : set.questions) {
    EXPECT_EQ(g.question.split, "val");
    EXPECT_EQ(g.scene, dataset().splits.at("val")[0]);
  }
  o.splits = {"test"};
  try {
    generate_questions(dataset(), o, "D/occ_infos.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("D/occ_infos.json"), std::string::npos) << e.what();
  }
  Dataset empty = dataset();
  empty.splits["test"] = {};
  EXPECT_THROW(generate_questions(empty, o, "D/occ_infos.json"), Error);
  o.splits = {};
  o.per_frame = 0;
  EXPECT_THROW(generate_questions(dataset(), o, "D/occ_infos.json"), Error);
}

TEST(QaGenerate, AgentsWithoutStatusGetNoStatusQuestions) {
  Dataset d = dataset();
  for (Scene& s : d.scenes)
    for (Frame& f : s.frames)
      for (AgentBox& a : f.agents) a.status = AgentStatus::None;  // as real converted infos
  QaGenerateOptions o;
  const QaSet set = generate_questions(d, o, "gen");
  ASSERT_FALSE(set.questions.empty());
  EXPECT_GT(set.stats.unknown_statuses, 0u);
  size_t status_filtered = 0;
  for (const auto& g : set.questions) {
    EXPECT_NE(g.question.type, QaType::Status) << g.question.question;
    const json p = json::parse(program_json(g.program));
    EXPECT_NE(p["attribute"], "status");
    // A status filter is only used where no object it could concern is in view, so it matches
    // nothing: "Are there any parked buses?" with no bus in view is "no", whatever the statuses.
    if (p["target"]["status"].is_null()) continue;
    ++status_filtered;
    EXPECT_TRUE(g.question.answer == "no" || g.question.answer == "0") << p.dump();
  }
  EXPECT_LT(status_filtered, set.questions.size() / 2);
}

}  // namespace
}  // namespace occ::language
