# Writes INPUT (the studio page) into OUTPUT as a C++ raw string literal.
file(READ ${INPUT} content)
string(FIND "${content}" ")occ_page\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter )occ_page\"")
endif()
file(WRITE ${OUTPUT}.tmp "// Generated from studio/page/index.html by embed_page.cmake; do not edit.\n#pragma once\nnamespace occ::studio {\ninline constexpr const char kEmbeddedPage[] = R\"occ_page(${content})occ_page\";\n}\n")
file(COPY_FILE ${OUTPUT}.tmp ${OUTPUT} ONLY_IF_DIFFERENT)
