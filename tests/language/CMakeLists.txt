# Language and actions: the action vocabulary, the unified vocabulary, the text tokenizer,
# scene graphs, NuScenes-QA generation and captions (docs/LANGUAGE.md).
occ_add_test(test_language_actions SOURCES test_actions.cpp LIBS occ_language TIMEOUT 120)
occ_add_test(test_language_vocabulary SOURCES test_vocabulary.cpp LIBS occ_text_tokenizer TIMEOUT 60)
# The text tokenizer served by occ-text-tokenizer --serve (what the torch commands use).
occ_add_test(test_language_text_tokenizer_process SOURCES test_text_tokenizer_process.cpp
             LIBS occ_text_tokenizer TIMEOUT 60)
target_compile_definitions(test_language_text_tokenizer_process PRIVATE
  OCC_TEXT_TOKENIZER_PROGRAM="$<TARGET_FILE:occ_text_tokenizer_exe>")
add_dependencies(test_language_text_tokenizer_process occ_text_tokenizer_exe)
# A 32000-piece model with LLaMA-2's settings, loaded like LLaMA-2's tokenizer.model (label slow: every
# test process trains it, ~17 s CPU).
occ_add_test(test_language_llama2_tokenizer SOURCES test_llama2_tokenizer.cpp LIBS occ_text_tokenizer LABEL slow TIMEOUT 300)
# The real LLaMA-2 tokenizer.model check exists only where a file is named at configure time.
set(OCC_LLAMA2_TOKENIZER "" CACHE FILEPATH "LLaMA-2's tokenizer.model, checked by test_language_llama2_tokenizer")
if(OCC_LLAMA2_TOKENIZER)
  target_compile_definitions(test_language_llama2_tokenizer PRIVATE
    OCC_LLAMA2_TOKENIZER_PATH="${OCC_LLAMA2_TOKENIZER}")
endif()

occ_add_test(test_language_qa_program SOURCES test_qa_program.cpp LIBS occ_language TIMEOUT 60)
occ_add_test(test_language_qa_generate SOURCES test_qa_generate.cpp LIBS occ_language TIMEOUT 120)
# The commands through the occ binary (built first).
occ_add_test(test_language_cli SOURCES test_language_cli.cpp LIBS occ_text_tokenizer TIMEOUT 300)
if(TARGET occ)
  add_dependencies(test_language_cli occ)
endif()
# On a converted real nuScenes info file (python3-numpy writes the pickle).
occ_add_test(test_language_nuscenes SOURCES test_language_nuscenes.cpp LIBS occ_language LABEL python TIMEOUT 300)
if(TARGET occ)
  add_dependencies(test_language_nuscenes occ)
endif()
