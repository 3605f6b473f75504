// NuScenes-QA accuracy (FACTS.md section 6): exact match of the top-1 answer, per question type
// (exist, count, object, status, comparison) and hop (H0, H1, all), and overall (pooled over
// every question).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace occ {

enum class QaType { Exist, Count, Object, Status, Comparison };
constexpr int kNumQaTypes = 5;
std::string_view qa_type_name(QaType t);  // "exist", ...
std::optional<QaType> parse_qa_type(std::string_view name);

struct QaQuestion {
  std::string sample_token;
  std::string question;
  std::string answer;  // ground truth
  QaType type = QaType::Exist;
  int num_hop = 0;  // 0 or 1
  std::string split;
};

struct QaPrediction {
  std::string sample_token;
  std::string question;
  std::string answer;
};

// {"questions": [{"sample_token", "question", "answer", "template_type", "num_hop", "split"}]}.
// Errors name the file and the question index.
std::vector<QaQuestion> read_qa_questions(const std::filesystem::path& path);
// {"predictions": [{"sample_token", "question", "answer"}]}, or a bare list of such objects.
std::vector<QaPrediction> read_qa_predictions(const std::filesystem::path& path);
// The same from a file's text; `file` names it in errors.
std::vector<QaQuestion> parse_qa_questions(std::string_view text, const std::string& file);
std::vector<QaPrediction> parse_qa_predictions(std::string_view text, const std::string& file);

// Lower case, surrounding white space and a final '.' removed, inner runs of spaces collapsed:
// "  Yes. " -> "yes". Exact match is applied after this.
std::string normalize_answer(std::string_view answer);

struct QaCounts {
  uint64_t correct = 0, total = 0;
  double accuracy() const;  // fraction; NaN when total == 0
};

struct QaAccuracy {
  // [type][hop], hop index 0 = H0, 1 = H1, 2 = all.
  std::array<std::array<QaCounts, 3>, kNumQaTypes> by_type{};
  QaCounts overall;
  uint64_t missing = 0;  // questions without a prediction (scored wrong)
};

// Matches predictions to questions by (sample_token, question text), in order for repeats.
QaAccuracy score_qa(const std::vector<QaQuestion>& questions,
                    const std::vector<QaPrediction>& predictions);

}  // namespace occ
