#include "language/qa_templates.h"

#include <vector>

namespace occ::language {
namespace {

// Statuses read as adjectives before the noun, or as clauses after it.
bool status_is_prefix(AgentStatus s) {
  return s == AgentStatus::Moving || s == AgentStatus::Stopped || s == AgentStatus::Parked ||
         s == AgentStatus::Standing;
}

std::string suffix_clause(AgentStatus s, bool plural) {
  switch (s) {
    case AgentStatus::NotStanding:
      return plural ? " that are not standing" : " that is not standing";
    case AgentStatus::WithRider:
      return " with a rider";
    case AgentStatus::WithoutRider:
      return " without a rider";
    default:
      return "";
  }
}

std::string noun_phrase(const ObjectFilter& f, bool plural) {
  std::string noun =
      f.category ? std::string(plural ? category_plural(*f.category) : category_words(*f.category))
                 : std::string(plural ? "things" : "thing");
  if (f.status == AgentStatus::None) return noun;
  if (status_is_prefix(f.status)) return std::string(status_name(f.status)) + " " + noun;
  return noun + suffix_clause(f.status, plural);
}

std::string with_article(const std::string& np) {
  const char c = np.empty() ? 'x' : np[0];
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return (vowel ? "an " : "a ") + np;
}

std::string referent_phrase(const QaProgram& p) {
  return p.referent_is_ego ? "me" : "the " + filter_singular(p.referent);
}

std::string where_phrase(const QaProgram& p) {
  return "to the " + std::string(relation_name(p.relation)) + " of " + referent_phrase(p);
}

// Templates as pieces: {P} plural target, {S} singular target, {W} " to the <rel> of <ref>"
// (empty at hop 0), {O} singular other object.
std::vector<std::string> templates(const QaProgram& p) {
  switch (p.type) {
    case QaType::Exist:
      return {"Are there any {P}{W}?", "Is there {aS}{W}?", "Are any {P} visible{W}?"};
    case QaType::Count:
      return {"How many {P} are there{W}?", "What number of {P} are there{W}?",
              "How many {P} can be seen{W}?"};
    case QaType::Object:
      return {"What is the {S}{W}?", "What kind of object is the {S}{W}?", "The {S}{W} is what?"};
    case QaType::Status:
      return {"What status is the {S}{W}?", "What is the status of the {S}{W}?",
              "The {S}{W} is in what status?"};
    case QaType::Comparison:
      if (p.attribute == Attribute::Status)
        return {"Does the {S}{W} have the same status as the {O}?",
                "Is the {S}{W} the same status as the {O}?",
                "There is {aO}; is it the same status as the {S}{W}?"};
      return {"Is the {S}{W} the same class as the {O}?",
              "Are the {S}{W} and the {O} the same kind of object?",
              "There is {aO}; is it the same type as the {S}{W}?"};
  }
  return {};
}

void replace_all(std::string& s, const std::string& key, const std::string& value) {
  for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size()))
    s.replace(at, key.size(), value);
}

}  // namespace

std::string filter_plural(const ObjectFilter& f) {
  return noun_phrase(f, true);
}
std::string filter_singular(const ObjectFilter& f) {
  return noun_phrase(f, false);
}

int template_count(const QaProgram& p) {
  return int(templates(p).size());
}

std::string phrase_question(const QaProgram& p, int index) {
  const auto t = templates(p);
  std::string s = t[size_t(index) % t.size()];
  replace_all(s, "{aS}", with_article(filter_singular(p.target)));
  replace_all(s, "{aO}", with_article(filter_singular(p.other)));
  replace_all(s, "{P}", filter_plural(p.target));
  replace_all(s, "{S}", filter_singular(p.target));
  replace_all(s, "{O}", filter_singular(p.other));
  replace_all(s, "{W}", p.hop == 1 ? " " + where_phrase(p) : "");
  return s;
}

}  // namespace occ::language
