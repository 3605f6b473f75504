# Model tests. Torch TUs are slow to compile (~20 s each), so there are only two of them.
occ_add_test(model_io_test SOURCES model_io_test.cpp LIBS occ_model occ_malloc)
occ_add_test(model_tokenizer_test SOURCES model_tokenizer_test.cpp LIBS occ_model occ_malloc TIMEOUT 240)
occ_add_test(model_tokenizer_slow_test SOURCES model_tokenizer_slow_test.cpp LIBS occ_model occ_malloc
             LABEL slow TIMEOUT 400)
