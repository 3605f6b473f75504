// CLEVR-style question templates (FACTS.md section 6): several phrasings per question type and
// hop, filled in from a program. The phrasing never changes the answer; the program alone does.
#pragma once

#include <string>

#include "language/qa_program.h"

namespace occ::language {

// Phrasings available for a program's (type, hop, attribute).
int template_count(const QaProgram& p);
// The question text of phrasing `index` (taken modulo template_count).
std::string phrase_question(const QaProgram& p, int index);

// Noun phrases of a filter: "moving cars", "bicycles with a rider", "pedestrians that are not
// standing", "things"; singular "moving car", ...
std::string filter_plural(const ObjectFilter& f);
std::string filter_singular(const ObjectFilter& f);

}  // namespace occ::language
