// The structured form of a NuScenes-QA question (its "program"), how it is evaluated on a scene
// graph, and its JSON form (the "program" field of qa.json; docs/LANGUAGE.md).
//
// Semantics (CLEVR-style, FACTS.md section 6):
//  - A filter selects objects by class and/or status ("moving cars", "things").
//  - Hop 0: the target set is every object matching the target filter. Hop 1: additionally the
//    object lies in `relation`'s 60-degree sector seen from the referent: "me" (the ego) or
//    "the <filter>", a filter matching exactly one object (the referent is never its own target).
//  - exist: yes/no, target set non-empty. count: its size (0..10). object: the class of the
//    unique target (its filter names no class). status: the status of the unique target (its
//    filter names a class and no status). comparison: whether the unique target and the unique
//    `other` object (hop-0 filter, a different object) share `attribute` (class or status).
//  - A status filter, or a status asked or compared, needs every object it could concern to have
//    a known status; otherwise the question is not asked (real infos may lack statuses).
#pragma once

#include <optional>
#include <string>

#include "analysis/qa_metrics.h"
#include "language/scene_graph.h"

namespace occ::language {

struct ObjectFilter {
  std::optional<AgentCategory> category;   // nullopt: any class ("thing")
  AgentStatus status = AgentStatus::None;  // None: any status

  bool matches(const GraphObject& o) const;
  // No impossible pair (a status this class cannot have).
  bool possible() const { return !category || status_possible(*category, status); }
  bool operator==(const ObjectFilter& o) const {
    return category == o.category && status == o.status;
  }
};

enum class Attribute { None, Class, Status };

struct QaProgram {
  QaType type = QaType::Exist;
  int hop = 0;
  ObjectFilter target;
  // Hop 1 only.
  Relation relation = Relation::Front;
  bool referent_is_ego = true;
  ObjectFilter referent;
  // Comparison only.
  ObjectFilter other;
  Attribute attribute = Attribute::None;
};

// The answer (a word of the 30-word answer vocabulary), or nullopt when the program cannot be
// asked on this graph: a referent or target that is not unique, an impossible filter, a status
// that is unknown, a count above 10.
std::optional<std::string> answer_program(const QaProgram& p, const SceneGraph& g);

// The 30 answers of FACTS.md section 6.
const std::vector<std::string>& answer_vocabulary();
bool in_answer_vocabulary(const std::string& answer);

// {"type", "hop", "target": {"class", "status"}, "relation", "referent": "me" | {...},
//  "other": {...}, "attribute"} (null where unused). from_program_json throws occ::Error naming
// `where` for unknown names or missing fields.
std::string program_json(const QaProgram& p);
QaProgram program_from_json(const std::string& json, const std::string& where);

}  // namespace occ::language
