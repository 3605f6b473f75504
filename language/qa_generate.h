// NuScenes-QA question generation from a dataset's scene graphs (`occ qa-generate`,
// docs/LANGUAGE.md): random programs per frame (deterministic for a seed), kept when the
// program can be asked (unique referents, no impossible pair, known statuses), phrased from the
// templates, then balanced: within each split and type, no answer keeps more than its type's
// share (kMaxAnswerShare) of the questions; questions of over-represented answers are dropped,
// chosen by the seed.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "analysis/qa_metrics.h"
#include "language/qa_program.h"

namespace occ::language {

// The balancing rule: the largest share one answer may hold within a type, indexed by QaType
// (exist, count, object, status, comparison). Yes/no types are balanced exactly.
constexpr std::array<double, kNumQaTypes> kMaxAnswerShare = {0.5, 0.25, 0.35, 0.4, 0.5};

struct QaGenerateOptions {
  std::vector<std::string> splits;  // empty: every split of the dataset
  uint64_t seed = 0;
  int per_frame = 12;  // questions kept per frame before balancing (spread over the types)
  int attempts = 80;   // random programs tried per frame and type
};

struct GeneratedQuestion {
  QaQuestion question;  // sample_token, question, answer, template_type, num_hop, split
  QaProgram program;
  std::string scene;
  int template_index = 0;
};

struct QaStats {
  size_t frames = 0;
  size_t before_balancing = 0;
  // Per type: answer -> count (after balancing).
  std::array<std::map<std::string, size_t>, kNumQaTypes> answers;
  std::array<std::array<size_t, 2>, kNumQaTypes> by_hop{};  // [type][hop]
  size_t impossible_statuses = 0;  // agents whose infos status is impossible for their class
  size_t unknown_statuses = 0;     // agents in view with no status (status templates skip them)
  // Agents in view whose status the reader derived from class and velocity (infos without
  // nuScenes attributes, AgentBox::status_derived; docs/DATA.md): status questions about them
  // rest on that rule.
  size_t derived_statuses = 0;

  size_t total() const;
  size_t type_total(QaType t) const;
  // Accuracy of always answering the type's most common answer; NaN for an empty type.
  double majority_baseline(QaType t) const;
  std::string majority_answer(QaType t) const;
  // Pooled over all questions: each type answered with its own majority answer.
  double majority_baseline() const;
};

struct QaSet {
  std::vector<GeneratedQuestion> questions;
  QaStats stats;
};

// Throws occ::Error naming `where` (the info file) for an unknown or empty split.
QaSet generate_questions(const Dataset& dataset, const QaGenerateOptions& options,
                         const std::string& where);

// {"questions": [{sample_token, question, answer, template_type, num_hop, split, scene,
// program}], "generator": {seed, per_frame, balancing, majority baselines}}: what
// `occ eval --qa` reads; atomic.
void write_questions(const std::filesystem::path& path, const QaSet& set,
                     const QaGenerateOptions& options);

}  // namespace occ::language
