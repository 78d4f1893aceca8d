# One static library per module (core, io, closures, rom, dem, calib, cfd, compare, cli), each linking only
# the modules cmake/ModuleGraph.cmake allows it. A module's sources see only the headers of the
# modules it reaches in that graph: each library's include path is a view of include/ holding
# those module folders alone (symbolic links under the build tree), so an include of a module it
# may not use fails to compile, and the test module_dependencies checks the direct edges. The
# executable is main.cpp on top of propdune::cli; propdune_lib links every module but cli (tests,
# benchmarks, fuzzers).
include(${PROJECT_SOURCE_DIR}/cmake/ModuleGraph.cmake)

# Third-party libraries of each module (PUBLIC where its headers use them). core carries what
# every translation unit is built with: fmt, OpenMP, the sanitizer flags and the version macros;
# and GSL, for the shared root finder and error-handler guard (core/root_find, core/gsl_error_guard).
set(PROPDUNE_EXTERNAL_core fmt::fmt OpenMP::OpenMP_CXX propdune_sanitizers GSL::gsl)
set(PROPDUNE_EXTERNAL_io nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus Eigen3::Eigen)
set(PROPDUNE_EXTERNAL_closures GSL::gsl tomlplusplus::tomlplusplus)
set(PROPDUNE_EXTERNAL_rom GSL::gsl SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixband
    SUNDIALS::sunlinsolband nlohmann_json::nlohmann_json)
set(PROPDUNE_EXTERNAL_dem Eigen3::Eigen GSL::gsl)
set(PROPDUNE_EXTERNAL_calib GSL::gsl nlohmann_json::nlohmann_json)
set(PROPDUNE_EXTERNAL_cfd Eigen3::Eigen nlohmann_json::nlohmann_json)
set(PROPDUNE_EXTERNAL_validate nlohmann_json::nlohmann_json)
set(PROPDUNE_EXTERNAL_cli CLI11::CLI11 nlohmann_json::nlohmann_json)

foreach(m IN LISTS PROPDUNE_MODULES)
  # The include view of module m: include/propdune/<d> for every module d that m reaches.
  set(view ${PROJECT_BINARY_DIR}/module-include/${m})
  file(REMOVE_RECURSE ${view})
  file(MAKE_DIRECTORY ${view}/propdune)
  foreach(d IN LISTS PROPDUNE_MODULE_CLOSURE_${m})
    if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/include/propdune/${d})
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/propdune/${d} ${view}/propdune/${d} SYMBOLIC)
    endif()
  endforeach()

  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/cli/main\\.cpp$")
  add_library(propdune_${m} STATIC ${sources})
  add_library(propdune::${m} ALIAS propdune_${m})
  target_include_directories(propdune_${m} PUBLIC ${view})
  list(TRANSFORM PROPDUNE_MODULE_DEPS_${m} PREPEND propdune_ OUTPUT_VARIABLE deps)
  target_link_libraries(propdune_${m} PUBLIC ${deps} ${PROPDUNE_EXTERNAL_${m}} PRIVATE propdune_warnings)
endforeach()
target_compile_definitions(propdune_core PUBLIC
  PROPDUNE_VERSION="${PROJECT_VERSION}"
  PROPDUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The build's git commit (core/build_info.hpp: provenance of a fitted set, of saved runs): a header
# regenerated at every build (cmake/GitCommit.cmake; "+dirty" for a tree that differs from HEAD,
# "unknown" outside a git tree), which core/build_info.cpp alone includes, so a new commit recompiles
# one file. Read at configure time it went stale, and a fitted set named a commit older than its code.
find_package(Git QUIET)
set(PROPDUNE_GIT_COMMIT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/propdune_git_commit.hpp)
add_custom_target(propdune_git_commit
  COMMAND ${CMAKE_COMMAND} -DGIT=${GIT_EXECUTABLE} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUTPUT=${PROPDUNE_GIT_COMMIT_HEADER} -P ${PROJECT_SOURCE_DIR}/cmake/GitCommit.cmake
  BYPRODUCTS ${PROPDUNE_GIT_COMMIT_HEADER}
  COMMENT "propdune: the build's git commit"
  VERBATIM)
add_dependencies(propdune_core propdune_git_commit)
target_include_directories(propdune_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# Every module but cli: what the tests, the benchmarks and the fuzzers link. The commands are the
# executable's alone (none of them is tested through the library), and leaving them out keeps a
# command's inline and template code from pulling its object file, and all it calls, into a test.
add_library(propdune_lib INTERFACE)
add_library(propdune::lib ALIAS propdune_lib)
set(library_modules ${PROPDUNE_MODULES})
list(REMOVE_ITEM library_modules cli)
list(TRANSFORM library_modules PREPEND propdune_ OUTPUT_VARIABLE all_modules)
target_link_libraries(propdune_lib INTERFACE ${all_modules})

add_executable(propdune ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
target_link_libraries(propdune PRIVATE propdune::cli propdune_warnings)
install(TARGETS propdune)
# The bundled closure sets beside the binary: closures_dir() finds <prefix>/share/propdune/closures
# from /proc/self/exe (an uninstalled build falls back to the source tree's closures/).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/closures/ DESTINATION share/propdune/closures
        FILES_MATCHING PATTERN "*.toml")
# The validation cases and references that `propdune validate` reads (validate::validation_dir(),
# the same lookup): case files, reference CSVs, the bedload matrices; not the measured results.
# Some suites run the bundled examples (../examples from validation/), installed beside it.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/validation/ DESTINATION share/propdune/validation
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.csv" PATTERN "results" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION share/propdune/examples FILES_MATCHING PATTERN "*.toml")
