// NuScenes-QA question and prediction files (analysis/qa_metrics.h), then scoring them.
#include "analysis/qa_metrics.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  const std::string_view text = fuzz::as_text(data, size);
  std::vector<QaQuestion> questions;
  std::vector<QaPrediction> predictions;
  fuzz::expect_only_occ_errors([&] { questions = parse_qa_questions(text, "questions.json"); });
  fuzz::expect_only_occ_errors([&] { predictions = parse_qa_predictions(text, "answers.json"); });
  const QaAccuracy acc = score_qa(questions, predictions);
  fuzz::require(acc.overall.total == questions.size() && acc.overall.correct <= acc.overall.total,
                "scores do not add up");
  return 0;
}
