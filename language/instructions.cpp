#include "language/instructions.h"

namespace occ::language {

const InstructionTemplates& instruction_templates() {
  static const InstructionTemplates t = {
      {"You are a driving assistant. You see the scene around the ego vehicle as semantic "
       "occupancy and answer in short words.",
       "You are an autonomous driving world model: you describe scenes, answer questions about "
       "them, forecast how they evolve and plan the ego vehicle's motion."},
      {"Describe the scene.", "What is around the ego vehicle?",
       "Describe the objects in view, their positions, states and future motion.",
       "Give a caption of this driving scene."},
      {"Answer the question about the scene with one word or number.",
       "Look at the scene and answer:", "Question about the scene:"},
      {"Plan the ego vehicle's waypoints for the next 3 seconds.",
       "Where will the ego vehicle be in 0.5, 1, 1.5, 2, 2.5 and 3 seconds?",
       "Given the command, plan the trajectory."},
      {"Predict the next scene.", "Forecast the occupancy of the next 3 seconds.",
       "What will the scene look like in 0.5 seconds?"},
  };
  return t;
}

std::vector<std::string> all_instruction_texts() {
  const InstructionTemplates& t = instruction_templates();
  std::vector<std::string> out;
  for (const auto* list : {&t.system, &t.caption, &t.qa, &t.plan, &t.forecast})
    out.insert(out.end(), list->begin(), list->end());
  return out;
}

}  // namespace occ::language
