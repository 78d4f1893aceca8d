# The library: one folder per module (core, closures, rom, dem, cfd, calib, io); the CLI is a thin
# layer on top, one file per command group.
file(GLOB PROPDUNE_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/closures/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/rom/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/dem/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/cfd/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/calib/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
add_library(propdune_lib STATIC ${PROPDUNE_LIB_SOURCES})
target_include_directories(propdune_lib PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(propdune_lib PUBLIC
  PROPDUNE_VERSION="${PROJECT_VERSION}"
  PROPDUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(propdune_lib
  PUBLIC fmt::fmt tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json GSL::gsl
         SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixband SUNDIALS::sunlinsolband
         Eigen3::Eigen OpenMP::OpenMP_CXX propdune_sanitizers
  PRIVATE propdune_warnings)

file(GLOB PROPDUNE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(propdune ${PROPDUNE_CLI_SOURCES})
target_link_libraries(propdune PRIVATE propdune_lib CLI11::CLI11 propdune_warnings)
install(TARGETS propdune)
# The bundled closure sets beside the binary: closures_dir() finds <prefix>/share/propdune/closures
# from /proc/self/exe (an uninstalled build falls back to the source tree's closures/).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/closures/ DESTINATION share/propdune/closures
        FILES_MATCHING PATTERN "*.toml")
