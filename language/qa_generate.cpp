#include "language/qa_generate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "language/internal/program_json.h"
#include "language/internal/random.h"
#include "language/qa_templates.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::language {
namespace {

using internal::Rng;
using nlohmann::json;

constexpr QaType kTypes[] = {QaType::Exist, QaType::Count, QaType::Object, QaType::Status,
                             QaType::Comparison};

const std::vector<AgentStatus>& statuses_of(AgentCategory c) {
  static const std::vector<AgentStatus> vehicle = {AgentStatus::Moving, AgentStatus::Stopped,
                                                   AgentStatus::Parked};
  static const std::vector<AgentStatus> pedestrian = {AgentStatus::Moving, AgentStatus::Standing,
                                                      AgentStatus::NotStanding};
  static const std::vector<AgentStatus> cycle = {AgentStatus::WithRider, AgentStatus::WithoutRider};
  static const std::vector<AgentStatus> none;
  if (c == AgentCategory::Pedestrian) return pedestrian;
  if (c == AgentCategory::Motorcycle || c == AgentCategory::Bicycle) return cycle;
  if (!has_statuses(c)) return none;
  return vehicle;
}

AgentStatus random_status(Rng& rng) {
  static const AgentStatus all[] = {AgentStatus::Moving,      AgentStatus::Stopped,
                                    AgentStatus::Parked,      AgentStatus::Standing,
                                    AgentStatus::NotStanding, AgentStatus::WithRider,
                                    AgentStatus::WithoutRider};
  return all[rng.below(7)];
}

// A filter drawn from an object in view (so that "yes" answers and unique referents occur), or
// at random over the possible (class, status) pairs.
ObjectFilter random_filter(const SceneGraph& g, Rng& rng, bool want_class, bool want_status) {
  ObjectFilter f;
  if (!g.objects.empty() && rng.chance(0.65)) {
    const GraphObject& o = g.objects[rng.below(g.objects.size())];
    if (want_class) f.category = o.category;
    if (want_status && o.status != AgentStatus::None) f.status = o.status;
    return f;
  }
  if (want_class) {
    f.category = AgentCategory(rng.below(kNumAgentCategories));
    const auto& st = statuses_of(*f.category);
    if (want_status && !st.empty()) f.status = st[rng.below(st.size())];
  } else if (want_status) {
    f.status = random_status(rng);
  }
  return f;
}

// A comparison needs two objects each named uniquely by a filter that does not give the compared
// attribute away (status comparisons name the class, class comparisons the status): mostly drawn
// from the objects such a filter singles out, else at random.
ObjectFilter unique_object_filter(const SceneGraph& g, Rng& rng, Attribute compared) {
  const bool by_class = compared == Attribute::Status;
  std::vector<ObjectFilter> unique;
  for (const GraphObject& o : g.objects) {
    ObjectFilter f;
    if (by_class)
      f.category = o.category;
    else if (o.status != AgentStatus::None)
      f.status = o.status;
    else
      continue;
    int n = 0;
    for (const GraphObject& other : g.objects) n += f.matches(other);
    if (n == 1) unique.push_back(f);
  }
  if (!unique.empty() && rng.chance(0.8)) return unique[rng.below(unique.size())];
  return random_filter(g, rng, by_class, !by_class);
}

// A program of type `t`: filters by type (object: status only; status: class only; comparison of
// classes: statuses only, of statuses: classes only), optional parts dropped at random.
QaProgram random_program(QaType t, const SceneGraph& g, Rng& rng) {
  QaProgram p;
  p.type = t;
  p.hop = int(rng.below(2));
  switch (t) {
    case QaType::Exist:
    case QaType::Count:
      p.target = random_filter(g, rng, rng.chance(0.85), rng.chance(0.5));
      break;
    case QaType::Object:
      p.target = random_filter(g, rng, false, rng.chance(0.7));
      break;
    case QaType::Status:
      p.target = random_filter(g, rng, true, false);
      break;
    case QaType::Comparison:
      p.attribute = rng.chance(0.5) ? Attribute::Class : Attribute::Status;
      p.target = unique_object_filter(g, rng, p.attribute);
      p.other = unique_object_filter(g, rng, p.attribute);
      break;
  }
  if (p.hop == 1) {
    p.referent_is_ego = g.objects.empty() || rng.chance(0.5);
    Eigen::Vector2d from = Eigen::Vector2d::Zero();
    if (!p.referent_is_ego) {
      const GraphObject& r = g.objects[rng.below(g.objects.size())];
      p.referent.category = r.category;
      if (r.status != AgentStatus::None && rng.chance(0.4)) p.referent.status = r.status;
      from = r.position;
    }
    // Mostly the sector of an object matching the target, so that the target can be found.
    std::vector<const GraphObject*> matching;
    for (const GraphObject& o : g.objects)
      if (p.target.matches(o) && (o.position - from).squaredNorm() > 0) matching.push_back(&o);
    p.relation = !matching.empty() && rng.chance(0.7)
                     ? relation_between(from, matching[rng.below(matching.size())]->position)
                     : Relation(rng.below(kNumRelations));
  }
  return p;
}

struct Candidate {
  GeneratedQuestion q;
  std::string key;  // the program's JSON: one question per program and frame
};

// Up to `per_frame` questions from the frame's candidates: the types take turns, and within a
// type the answers take turns, so that balancing later drops as little as possible.
std::vector<GeneratedQuestion> pick(std::array<std::vector<Candidate>, kNumQaTypes>& by_type,
                                    int per_frame, Rng& rng) {
  std::array<std::map<std::string, std::vector<size_t>>, kNumQaTypes> groups;
  for (int t = 0; t < kNumQaTypes; ++t)
    for (size_t i = 0; i < by_type[size_t(t)].size(); ++i)
      groups[size_t(t)][by_type[size_t(t)][i].q.question.answer].push_back(i);
  std::vector<GeneratedQuestion> out;
  bool any = true;
  while (int(out.size()) < per_frame && any) {
    any = false;
    for (int t = 0; t < kNumQaTypes && int(out.size()) < per_frame; ++t) {
      auto& gs = groups[size_t(t)];
      if (gs.empty()) continue;
      auto it = gs.begin();
      std::advance(it, long(rng.below(gs.size())));
      auto& idx = it->second;
      const size_t k = rng.below(idx.size());
      out.push_back(by_type[size_t(t)][idx[k]].q);
      idx.erase(idx.begin() + long(k));
      if (idx.empty()) gs.erase(it);
      any = true;
    }
  }
  return out;
}

// The balancing rule: the largest per-answer cap c with c <= share * sum_a min(n_a, c).
size_t answer_cap(const std::map<std::string, std::vector<size_t>>& by_answer, double share) {
  size_t hi = 0;
  for (const auto& [a, v] : by_answer) hi = std::max(hi, v.size());
  for (size_t c = hi; c > 0; --c) {
    size_t kept = 0;
    for (const auto& [a, v] : by_answer) kept += std::min(v.size(), c);
    if (double(c) <= share * double(kept) + 1e-9) return c;
  }
  return 0;
}

}  // namespace

size_t QaStats::type_total(QaType t) const {
  size_t n = 0;
  for (const auto& [a, c] : answers[size_t(t)]) n += c;
  return n;
}

size_t QaStats::total() const {
  size_t n = 0;
  for (QaType t : kTypes) n += type_total(t);
  return n;
}

std::string QaStats::majority_answer(QaType t) const {
  std::string best;
  size_t n = 0;
  for (const auto& [a, c] : answers[size_t(t)])
    if (c > n) best = a, n = c;
  return best;
}

double QaStats::majority_baseline(QaType t) const {
  const size_t total = type_total(t);
  if (!total) return std::numeric_limits<double>::quiet_NaN();
  return double(answers[size_t(t)].at(majority_answer(t))) / double(total);
}

double QaStats::majority_baseline() const {
  size_t right = 0;
  for (QaType t : kTypes)
    if (type_total(t)) right += answers[size_t(t)].at(majority_answer(t));
  const size_t n = total();
  return n ? double(right) / double(n) : std::numeric_limits<double>::quiet_NaN();
}

QaSet generate_questions(const Dataset& dataset, const QaGenerateOptions& o,
                         const std::string& where) {
  if (o.per_frame < 1) throw Error(where, "--per-frame must be at least 1");
  if (o.attempts < 1) throw Error(where, "--attempts must be at least 1");
  std::vector<std::string> splits = o.splits;
  if (splits.empty())
    for (const auto& [name, scenes] : dataset.splits) splits.push_back(name);
  if (splits.empty()) throw Error(where, "the dataset has no splits");

  QaSet set;
  for (const std::string& split : splits) {
    std::vector<const Scene*> scenes;
    try {
      scenes = dataset.split(split);
    } catch (const Error& e) {
      throw Error(where, e.problem());
    }
    size_t frames = 0;
    for (const Scene* s : scenes) frames += s->frames.size();
    if (!frames) throw Error(where, "split '" + split + "' has no frames");

    // Step 1: candidates per frame, picked per frame.
    std::vector<GeneratedQuestion> split_questions;
    for (const Scene* scene : scenes) {
      for (const Frame& frame : scene->frames) {
        ++set.stats.frames;
        const SceneGraph g = build_scene_graph(*scene, frame);
        set.stats.impossible_statuses += size_t(g.impossible_statuses);
        for (const GraphObject& ob : g.objects) {
          set.stats.unknown_statuses += has_statuses(ob.category) && ob.status == AgentStatus::None;
          set.stats.derived_statuses +=
              ob.status != AgentStatus::None && frame.agents[size_t(ob.agent)].status_derived;
        }
        Rng rng(o.seed, frame.token);
        std::array<std::vector<Candidate>, kNumQaTypes> by_type;
        std::set<std::string> seen;
        for (QaType t : kTypes) {
          // Comparisons need two uniquely named objects: most random ones fail, so try more.
          const int attempts = t == QaType::Comparison ? 4 * o.attempts : o.attempts;
          for (int a = 0; a < attempts; ++a) {
            const QaProgram p = random_program(t, g, rng);
            const auto answer = answer_program(p, g);
            if (!answer) continue;
            std::string key = program_json(p);
            if (!seen.insert(key).second) continue;
            Candidate c;
            c.key = std::move(key);
            c.q.program = p;
            c.q.scene = scene->name;
            c.q.template_index = int(rng.below(size_t(template_count(p))));
            c.q.question.sample_token = frame.token;
            c.q.question.question = phrase_question(p, c.q.template_index);
            c.q.question.answer = *answer;
            c.q.question.type = t;
            c.q.question.num_hop = p.hop;
            c.q.question.split = split;
            by_type[size_t(t)].push_back(std::move(c));
          }
        }
        for (GeneratedQuestion& q : pick(by_type, o.per_frame, rng))
          split_questions.push_back(std::move(q));
      }
    }
    set.stats.before_balancing += split_questions.size();

    // Step 2: balance answers within each type of this split.
    std::vector<bool> keep(split_questions.size(), true);
    Rng rng(o.seed, "balance:" + split);
    for (QaType t : kTypes) {
      std::map<std::string, std::vector<size_t>> by_answer;
      for (size_t i = 0; i < split_questions.size(); ++i)
        if (split_questions[i].question.type == t)
          by_answer[split_questions[i].question.answer].push_back(i);
      if (by_answer.empty()) continue;
      // With fewer distinct answers than the share allows, the cap is one answer in k (a single
      // answer is never kept: it would teach nothing but the answer).
      const double share = std::max(kMaxAnswerShare[size_t(t)],
                                    by_answer.size() > 1 ? 1.0 / double(by_answer.size()) : 0.0);
      const size_t cap = answer_cap(by_answer, share);
      for (auto& [answer, idx] : by_answer) {
        rng.shuffle(idx);
        for (size_t k = cap; k < idx.size(); ++k) keep[idx[k]] = false;
      }
    }
    for (size_t i = 0; i < split_questions.size(); ++i) {
      if (!keep[i]) continue;
      const QaQuestion& q = split_questions[i].question;
      ++set.stats.answers[size_t(q.type)][q.answer];
      ++set.stats.by_hop[size_t(q.type)][size_t(q.num_hop)];
      set.questions.push_back(std::move(split_questions[i]));
    }
  }
  return set;
}

void write_questions(const std::filesystem::path& path, const QaSet& set,
                     const QaGenerateOptions& o) {
  json qs = json::array();
  for (const GeneratedQuestion& g : set.questions) {
    const QaQuestion& q = g.question;
    qs.push_back({{"sample_token", q.sample_token},
                  {"question", q.question},
                  {"answer", q.answer},
                  {"template_type", std::string(qa_type_name(q.type))},
                  {"num_hop", q.num_hop},
                  {"split", q.split},
                  {"scene", g.scene},
                  {"program", internal::program_to_json(g.program)}});
  }
  json gen;
  gen["seed"] = o.seed;
  gen["per_frame"] = o.per_frame;
  gen["attempts"] = o.attempts;
  gen["frames"] = set.stats.frames;
  gen["questions"] = set.stats.total();
  gen["before_balancing"] = set.stats.before_balancing;
  // Per agent in view and frame: statuses the infos did not give but the reader derived.
  gen["derived_statuses"] = set.stats.derived_statuses;
  json share, baseline;
  for (QaType t : kTypes) {
    const std::string name(qa_type_name(t));
    share[name] = kMaxAnswerShare[size_t(t)];
    if (set.stats.type_total(t))
      baseline[name] = {{"answer", set.stats.majority_answer(t)},
                        {"accuracy", set.stats.majority_baseline(t)}};
  }
  if (set.stats.total()) baseline["overall"] = set.stats.majority_baseline();
  gen["max_answer_share"] = share;
  gen["majority_baseline"] = baseline;
  json out;
  out["questions"] = std::move(qs);
  out["generator"] = std::move(gen);
  write_text_atomic(path, out.dump(1) + "\n");
}

}  // namespace occ::language
