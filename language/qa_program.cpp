#include "language/qa_program.h"

#include <algorithm>

#include "language/internal/program_json.h"
#include "scenes/error.h"

namespace occ::language {
namespace {

using nlohmann::json;

constexpr int kMaxCount = 10;  // the answer vocabulary's counts are 0..10

// Whether every object the filter could concern has a known status (else "moving cars" might
// miss a moving car whose status the infos do not hold).
bool decidable(const ObjectFilter& f, const SceneGraph& g) {
  if (f.status == AgentStatus::None) return true;
  for (const GraphObject& o : g.objects) {
    if (o.status != AgentStatus::None) continue;
    if (f.category ? o.category == *f.category : status_possible(o.category, f.status))
      return false;
  }
  return true;
}

// Index of the unique object matching `f` (among those not excluded), or -1.
int unique_match(const std::vector<int>& candidates, const SceneGraph& g, const ObjectFilter& f) {
  int found = -1;
  for (int i : candidates) {
    if (!f.matches(g.objects[size_t(i)])) continue;
    if (found >= 0) return -1;
    found = i;
  }
  return found;
}

std::string count_word(int n) {
  return std::to_string(n);
}

json filter_json(const ObjectFilter& f) {
  json j;
  j["class"] = f.category ? json(std::string(category_words(*f.category))) : json(nullptr);
  j["status"] =
      f.status != AgentStatus::None ? json(std::string(status_name(f.status))) : json(nullptr);
  return j;
}

ObjectFilter filter_from(const json& j, const std::string& where) {
  ObjectFilter f;
  if (!j.is_object()) throw Error(where, "program filter is not an object");
  const json& c = j.at("class");
  if (!c.is_null()) {
    const auto cat = parse_category(c.get<std::string>());
    if (!cat) throw Error(where, "program names unknown class \"" + c.get<std::string>() + "\"");
    f.category = cat;
  }
  const json& s = j.at("status");
  if (!s.is_null()) {
    const auto st = parse_status(s.get<std::string>());
    if (!st || *st == AgentStatus::None)
      throw Error(where, "program names unknown status \"" + s.get<std::string>() + "\"");
    f.status = *st;
  }
  return f;
}

const char* attribute_name(Attribute a) {
  switch (a) {
    case Attribute::Class:
      return "class";
    case Attribute::Status:
      return "status";
    case Attribute::None:
      break;
  }
  return nullptr;
}

}  // namespace

bool ObjectFilter::matches(const GraphObject& o) const {
  if (category && o.category != *category) return false;
  return status == AgentStatus::None || o.status == status;
}

const std::vector<std::string>& answer_vocabulary() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> a;
    for (int i = 0; i <= kMaxCount; ++i) a.push_back(std::to_string(i));
    a.push_back("yes");
    a.push_back("no");
    for (int c = 0; c < kNumAgentCategories; ++c)
      a.push_back(std::string(category_words(AgentCategory(c))));
    for (AgentStatus s :
         {AgentStatus::Moving, AgentStatus::Stopped, AgentStatus::Parked, AgentStatus::Standing,
          AgentStatus::NotStanding, AgentStatus::WithRider, AgentStatus::WithoutRider})
      a.push_back(std::string(status_name(s)));
    return a;
  }();
  return v;
}

bool in_answer_vocabulary(const std::string& answer) {
  const auto& v = answer_vocabulary();
  return std::find(v.begin(), v.end(), answer) != v.end();
}

std::optional<std::string> answer_program(const QaProgram& p, const SceneGraph& g) {
  if (p.hop != 0 && p.hop != 1) return std::nullopt;
  if (!p.target.possible() || !decidable(p.target, g)) return std::nullopt;

  // Step 1: the candidate set, after the relation of hop 1.
  std::vector<int> all(g.objects.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  std::vector<int> candidates;
  if (p.hop == 0) {
    candidates = all;
  } else {
    Eigen::Vector2d from = Eigen::Vector2d::Zero();
    int referent = -1;
    if (!p.referent_is_ego) {
      if (!p.referent.possible() || !decidable(p.referent, g)) return std::nullopt;
      referent = unique_match(all, g, p.referent);
      if (referent < 0) return std::nullopt;
      from = g.objects[size_t(referent)].position;
    }
    for (int i : all)
      if (i != referent && relation_between(from, g.objects[size_t(i)].position) == p.relation)
        candidates.push_back(i);
  }

  // Step 2: the question type on the target filter.
  switch (p.type) {
    case QaType::Exist:
    case QaType::Count: {
      int n = 0;
      for (int i : candidates) n += p.target.matches(g.objects[size_t(i)]);
      if (p.type == QaType::Exist) return n > 0 ? "yes" : "no";
      if (n > kMaxCount) return std::nullopt;
      return count_word(n);
    }
    case QaType::Object: {
      if (p.target.category) return std::nullopt;  // asking the class it names
      const int t = unique_match(candidates, g, p.target);
      if (t < 0) return std::nullopt;
      return std::string(category_words(g.objects[size_t(t)].category));
    }
    case QaType::Status: {
      if (!p.target.category || p.target.status != AgentStatus::None) return std::nullopt;
      if (!has_statuses(*p.target.category)) return std::nullopt;
      const int t = unique_match(candidates, g, p.target);
      if (t < 0 || g.objects[size_t(t)].status == AgentStatus::None) return std::nullopt;
      return std::string(status_name(g.objects[size_t(t)].status));
    }
    case QaType::Comparison: {
      if (p.attribute == Attribute::None) return std::nullopt;
      if (!p.other.possible() || !decidable(p.other, g)) return std::nullopt;
      const int t = unique_match(candidates, g, p.target);
      const int o = unique_match(all, g, p.other);
      if (t < 0 || o < 0 || t == o) return std::nullopt;
      const GraphObject& a = g.objects[size_t(t)];
      const GraphObject& b = g.objects[size_t(o)];
      if (p.attribute == Attribute::Class) return a.category == b.category ? "yes" : "no";
      if (!has_statuses(a.category) || !has_statuses(b.category) || a.status == AgentStatus::None ||
          b.status == AgentStatus::None)
        return std::nullopt;
      return a.status == b.status ? "yes" : "no";
    }
  }
  return std::nullopt;
}

namespace internal {

json program_to_json(const QaProgram& p) {
  json j;
  j["type"] = std::string(qa_type_name(p.type));
  j["hop"] = p.hop;
  j["target"] = filter_json(p.target);
  j["relation"] = p.hop == 1 ? json(std::string(relation_name(p.relation))) : json(nullptr);
  if (p.hop == 1)
    j["referent"] = p.referent_is_ego ? json("me") : filter_json(p.referent);
  else
    j["referent"] = nullptr;
  j["other"] = p.type == QaType::Comparison ? filter_json(p.other) : json(nullptr);
  const char* attr = p.type == QaType::Object   ? "class"
                     : p.type == QaType::Status ? "status"
                                                : attribute_name(p.attribute);
  j["attribute"] = attr ? json(attr) : json(nullptr);
  return j;
}

QaProgram program_from_json(const json& j, const std::string& where) {
  QaProgram p;
  try {
    if (!j.is_object()) throw Error(where, "program is not an object");
    const std::string type = j.at("type").get<std::string>();
    const auto t = parse_qa_type(type);
    if (!t) throw Error(where, "program has unknown type \"" + type + "\"");
    p.type = *t;
    p.hop = j.at("hop").get<int>();
    if (p.hop != 0 && p.hop != 1) throw Error(where, "program hop must be 0 or 1");
    p.target = filter_from(j.at("target"), where);
    if (p.hop == 1) {
      const std::string rel = j.at("relation").get<std::string>();
      const auto r = parse_relation(rel);
      if (!r) throw Error(where, "program has unknown relation \"" + rel + "\"");
      p.relation = *r;
      const json& ref = j.at("referent");
      p.referent_is_ego = ref.is_string() && ref.get<std::string>() == "me";
      if (!p.referent_is_ego) p.referent = filter_from(ref, where);
    }
    if (p.type == QaType::Comparison) {
      p.other = filter_from(j.at("other"), where);
      const std::string a = j.at("attribute").get<std::string>();
      if (a == "class")
        p.attribute = Attribute::Class;
      else if (a == "status")
        p.attribute = Attribute::Status;
      else
        throw Error(where, "program compares unknown attribute \"" + a + "\"");
    }
  } catch (const json::exception& e) {
    throw Error(where, std::string("malformed program: ") + e.what());
  }
  return p;
}

}  // namespace internal

std::string program_json(const QaProgram& p) {
  return internal::program_to_json(p).dump();
}

QaProgram program_from_json(const std::string& text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(where, std::string("program is not valid JSON: ") + e.what());
  }
  return internal::program_from_json(j, where);
}

}  // namespace occ::language
