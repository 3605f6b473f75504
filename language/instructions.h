// The instruction templates of the world model's tasks (stage 2 captions, stage 3 QA and
// planning prompts). They are part of the text tokenizer's training text, so the prompts the
// world model sees tokenize compactly, and the world model builds its prompts from them.
#pragma once

#include <string>
#include <vector>

namespace occ::language {

struct InstructionTemplates {
  std::vector<std::string> system;    // system prompts
  std::vector<std::string> caption;   // "describe the scene" requests
  std::vector<std::string> qa;        // put before a NuScenes-QA question
  std::vector<std::string> plan;      // "plan the ego's next 3 s" requests
  std::vector<std::string> forecast;  // "predict the next scenes" requests
};

const InstructionTemplates& instruction_templates();
// Every template, flattened, for the text tokenizer.
std::vector<std::string> all_instruction_texts();

}  // namespace occ::language
