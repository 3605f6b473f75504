#include "analysis/qa_metrics.h"

#include <cctype>
#include <limits>
#include <map>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"

namespace occ {
namespace {

constexpr std::array<std::string_view, kNumQaTypes> kTypeNames = {"exist", "count", "object",
                                                                  "status", "comparison"};

nlohmann::json parse_json_text(std::string_view text, const std::string& where) {
  check_json_limits(text, where);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
}

// Answers are strings in NuScenes-QA, but counts sometimes arrive as numbers.
std::string answer_text(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  throw std::runtime_error("answer is not a string");
}

}  // namespace

std::string_view qa_type_name(QaType t) {
  return kTypeNames[size_t(t)];
}

std::optional<QaType> parse_qa_type(std::string_view name) {
  for (size_t i = 0; i < kTypeNames.size(); ++i)
    if (kTypeNames[i] == name) return QaType(i);
  return std::nullopt;
}

std::vector<QaQuestion> read_qa_questions(const std::filesystem::path& path) {
  return parse_qa_questions(read_json_file(path), path.string());
}

std::vector<QaPrediction> read_qa_predictions(const std::filesystem::path& path) {
  return parse_qa_predictions(read_json_file(path), path.string());
}

std::vector<QaQuestion> parse_qa_questions(std::string_view text, const std::string& file) {
  const nlohmann::json j = parse_json_text(text, file);
  if (!j.is_object() || !j.contains("questions") || !j["questions"].is_array())
    throw Error(file, "expected an object with a \"questions\" array");
  std::vector<QaQuestion> out;
  const auto& qs = j["questions"];
  for (size_t i = 0; i < qs.size(); ++i) {
    const std::string where = file + " question " + std::to_string(i);
    try {
      const auto& q = qs[i];
      QaQuestion x;
      x.sample_token = q.at("sample_token").get<std::string>();
      x.question = q.at("question").get<std::string>();
      x.answer = answer_text(q.at("answer"));
      const std::string type = q.at("template_type").get<std::string>();
      const auto t = parse_qa_type(type);
      if (!t) throw Error(where, "unknown template_type \"" + type + "\"");
      x.type = *t;
      // Compared as a JSON value: get<int>() of a float such as 1e20 is undefined behaviour.
      const nlohmann::json& hop = q.at("num_hop");
      if (hop != 0 && hop != 1) throw Error(where, "num_hop must be 0 or 1");
      x.num_hop = hop == 1 ? 1 : 0;
      x.split = q.value("split", std::string());
      out.push_back(std::move(x));
    } catch (const nlohmann::json::exception& e) {
      throw Error(where, std::string("bad field: ") + e.what());
    } catch (const std::runtime_error& e) {
      if (dynamic_cast<const Error*>(&e)) throw;
      throw Error(where, e.what());
    }
  }
  return out;
}

std::vector<QaPrediction> parse_qa_predictions(std::string_view text, const std::string& file) {
  const nlohmann::json j = parse_json_text(text, file);
  const nlohmann::json* list = &j;
  if (j.is_object() && j.contains("predictions")) list = &j["predictions"];
  if (!list->is_array()) throw Error(file, "expected a \"predictions\" array (or a bare array)");
  std::vector<QaPrediction> out;
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where = file + " prediction " + std::to_string(i);
    try {
      const auto& p = (*list)[i];
      out.push_back({p.at("sample_token").get<std::string>(), p.at("question").get<std::string>(),
                     answer_text(p.at("answer"))});
    } catch (const nlohmann::json::exception& e) {
      throw Error(where, std::string("bad field: ") + e.what());
    } catch (const std::runtime_error& e) {
      throw Error(where, e.what());
    }
  }
  return out;
}

std::string normalize_answer(std::string_view a) {
  std::string out;
  bool space = false;
  for (char ch : a) {
    if (std::isspace(static_cast<unsigned char>(ch))) {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += char(std::tolower(static_cast<unsigned char>(ch)));
  }
  if (!out.empty() && out.back() == '.') out.pop_back();
  return out;
}

double QaCounts::accuracy() const {
  return total ? double(correct) / double(total) : std::numeric_limits<double>::quiet_NaN();
}

QaAccuracy score_qa(const std::vector<QaQuestion>& questions,
                    const std::vector<QaPrediction>& predictions) {
  std::multimap<std::pair<std::string, std::string>, const QaPrediction*> by_key;
  for (const auto& p : predictions) by_key.emplace(std::make_pair(p.sample_token, p.question), &p);
  QaAccuracy acc;
  for (const auto& q : questions) {
    auto it = by_key.find({q.sample_token, q.question});
    bool ok = false;
    if (it == by_key.end()) {
      acc.missing++;
    } else {
      ok = normalize_answer(it->second->answer) == normalize_answer(q.answer);
      by_key.erase(it);  // a repeated question takes the next prediction
    }
    for (int h : {q.num_hop, 2}) {
      auto& c = acc.by_type[size_t(q.type)][size_t(h)];
      c.total++;
      c.correct += ok;
    }
    acc.overall.total++;
    acc.overall.correct += ok;
  }
  return acc;
}

}  // namespace occ
