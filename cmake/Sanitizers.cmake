# -DPROPDUNE_SANITIZE=ON builds everything with AddressSanitizer and UndefinedBehaviorSanitizer.
option(PROPDUNE_SANITIZE "Build with ASan + UBSan" OFF)
add_library(propdune_sanitizers INTERFACE)
if(PROPDUNE_SANITIZE)
  target_compile_options(propdune_sanitizers INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(propdune_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
# With PROPDUNE_FUZZ (clang) the library is also instrumented for coverage-guided fuzzing.
if(PROPDUNE_FUZZ)
  target_compile_options(propdune_sanitizers INTERFACE -fsanitize=fuzzer-no-link)
endif()
