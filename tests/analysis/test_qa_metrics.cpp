// NuScenes-QA accuracy by hand: per type and hop, overall, answer normalisation, missing answers.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "analysis/qa_metrics.h"
#include "scenes/error.h"
#include "synthetic_world.h"

namespace occ {
namespace {

TEST(QaMetrics, PerTypeHopAndOverallByHand) {
  const std::vector<QaQuestion> q = {
      {"a", "Are there any moving trucks?", "yes", QaType::Exist, 0, "val"},
      {"a", "How many parked cars are there?", "2", QaType::Count, 0, "val"},
      {"b", "How many cars are to the front of me?", "3", QaType::Count, 1, "val"},
      {"b", "What status is the bus to the front left of me?", "moving", QaType::Status, 1, "val"},
      {"c", "Is the truck the same status as the car?", "no", QaType::Comparison, 1, "val"},
      {"c", "What is the object to the back of me?", "traffic cone", QaType::Object, 1, "val"},
  };
  const std::vector<QaPrediction> p = {
      {"a", "Are there any moving trucks?", " Yes."},  // normalised match
      {"a", "How many parked cars are there?", "3"},   // wrong
      {"b", "How many cars are to the front of me?", "3"},
      {"b", "What status is the bus to the front left of me?", "stopped"},
      {"c", "What is the object to the back of me?", "Traffic  Cone"},
      // the comparison question is unanswered
  };
  const QaAccuracy a = score_qa(q, p);
  EXPECT_EQ(a.overall.total, 6u);
  EXPECT_EQ(a.overall.correct, 3u);
  EXPECT_DOUBLE_EQ(a.overall.accuracy(), 0.5);
  EXPECT_EQ(a.missing, 1u);
  const auto& count = a.by_type[size_t(QaType::Count)];
  EXPECT_DOUBLE_EQ(count[0].accuracy(), 0.0);  // H0: 0 / 1
  EXPECT_DOUBLE_EQ(count[1].accuracy(), 1.0);  // H1: 1 / 1
  EXPECT_DOUBLE_EQ(count[2].accuracy(), 0.5);  // all
  EXPECT_DOUBLE_EQ(a.by_type[size_t(QaType::Exist)][2].accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(a.by_type[size_t(QaType::Status)][1].accuracy(), 0.0);
  EXPECT_DOUBLE_EQ(a.by_type[size_t(QaType::Object)][1].accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(a.by_type[size_t(QaType::Comparison)][1].accuracy(), 0.0);
  EXPECT_TRUE(std::isnan(a.by_type[size_t(QaType::Exist)][1].accuracy()));  // no H1 exist question
}

TEST(QaMetrics, Normalisation) {
  EXPECT_EQ(normalize_answer("  Not   Standing. "), "not standing");
  EXPECT_EQ(normalize_answer("2"), "2");
  EXPECT_EQ(normalize_answer(""), "");
}

TEST(QaMetrics, FilesAndErrors) {
  testing::TempDir dir;
  const auto qf = dir.path() / "q.json", pf = dir.path() / "p.json";
  std::ofstream(qf) << R"({"questions": [
    {"sample_token": "a", "question": "How many cars?", "answer": "2", "template_type": "count", "num_hop": 0, "split": "val"},
    {"sample_token": "a", "question": "Any buses?", "answer": "no", "template_type": "exist", "num_hop": 1, "split": "val"}]})";
  std::ofstream(pf)
      << R"({"predictions": [{"sample_token": "a", "question": "How many cars?", "answer": 2},
                                            {"sample_token": "a", "question": "Any buses?", "answer": "yes"}]})";
  const QaAccuracy a = score_qa(read_qa_questions(qf), read_qa_predictions(pf));
  EXPECT_EQ(a.overall.correct, 1u);
  std::ofstream(qf)
      << R"({"questions": [{"sample_token": "a", "question": "?", "answer": "2", "template_type": "colour", "num_hop": 0}]})";
  try {
    read_qa_questions(qf);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("q.json question 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("colour"), std::string::npos);
  }
  std::ofstream(pf) << "[{";
  EXPECT_THROW(read_qa_predictions(pf), Error);
  EXPECT_THROW(read_qa_questions(dir.path() / "none.json"), Error);
}

}  // namespace
}  // namespace occ
