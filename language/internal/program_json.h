// JSON form of QaProgram as nlohmann::json, for the writers and readers inside occ_language
// (public headers carry it as a string).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "language/qa_program.h"

namespace occ::language::internal {

nlohmann::json program_to_json(const QaProgram& p);
QaProgram program_from_json(const nlohmann::json& j, const std::string& where);

}  // namespace occ::language::internal
