# libFuzzer targets (clang only): one executable per fuzz_*.cpp, each defining
# LLVMFuzzerTestOneInput. The library is built with the same -fsanitize=fuzzer-no-link,address,
# undefined flags (configure the whole tree with -DPROPDUNE_FUZZ=ON -DPROPDUNE_SANITIZE=ON, see
# scripts/fuzz.sh); seeds are in fuzz/corpus/<target>/ and the crashes found are kept in
# fuzz/regressions/<target>/, replayed by the unit tests.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PROPDUNE_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
endif()
file(GLOB PROPDUNE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src IN LISTS PROPDUNE_FUZZ_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE propdune_lib)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
