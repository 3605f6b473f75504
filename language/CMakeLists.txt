# occ_language: NuScenes-QA questions, scene captions, the action vocabulary, the text tokenizer
# and the unified vocabulary, all without libtorch (the world model links this library).
# SentencePiece stays private: its headers appear only in text_tokenizer.cpp.
add_library(occ_language STATIC
  actions.cpp
  captions.cpp
  instructions.cpp
  qa_generate.cpp
  qa_program.cpp
  qa_templates.cpp
  scene_graph.cpp
  text_tokenizer.cpp
  vocabulary.cpp
)
target_include_directories(occ_language PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_language
  PUBLIC occ_scenes occ_analysis
  PRIVATE sentencepiece sentencepiece_train Threads::Threads occ_warnings)
