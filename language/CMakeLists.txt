# occ_language: NuScenes-QA questions, scene captions, the action vocabulary and the unified
# vocabulary, all without libtorch (the world model links this library).
add_library(occ_language STATIC
  actions.cpp
  captions.cpp
  instructions.cpp
  qa_generate.cpp
  qa_program.cpp
  qa_templates.cpp
  scene_graph.cpp
  text_tokenizer_process.cpp
  vocabulary.cpp
)
target_include_directories(occ_language PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_language
  PUBLIC occ_scenes occ_analysis
  PRIVATE Threads::Threads occ_warnings)

# occ_text_tokenizer: the SentencePiece text tokenizer (text_tokenizer.h), private SentencePiece.
# A library of its own because Debian's libsentencepiece carries protobuf-lite, and protobuf-lite
# and libtorch's full libprotobuf in one process crash at load (protobuf's static initialisers
# bind to the other library's symbols). So nothing that loads libtorch may link this: the `occ`
# binary runs `occ train text-tokenizer` as the separate executable occ-text-tokenizer.
add_library(occ_text_tokenizer STATIC text_tokenizer.cpp)
target_link_libraries(occ_text_tokenizer
  PUBLIC occ_language
  PRIVATE sentencepiece sentencepiece_train occ_warnings)
