# Language and actions: the action vocabulary, the unified vocabulary, the text tokenizer,
# scene graphs, NuScenes-QA generation and captions (docs/LANGUAGE.md).
occ_add_test(test_language_actions SOURCES test_actions.cpp LIBS occ_language TIMEOUT 120)
occ_add_test(test_language_vocabulary SOURCES test_vocabulary.cpp LIBS occ_language TIMEOUT 60)

occ_add_test(test_language_qa_program SOURCES test_qa_program.cpp LIBS occ_language TIMEOUT 60)
