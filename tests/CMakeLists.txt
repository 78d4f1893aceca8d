include(Catch)
file(GLOB PROPDUNE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(propdune_tests ${PROPDUNE_TEST_SOURCES})
target_link_libraries(propdune_tests PRIVATE propdune_lib Catch2::Catch2WithMain propdune_warnings)
target_compile_definitions(propdune_tests PRIVATE
  PROPDUNE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
# A discovered test whose filter matches no Catch test fails rather than passing empty.
catch_discover_tests(propdune_tests PROPERTIES LABELS unit FAIL_REGULAR_EXPRESSION "No tests ran")
# No test name may hold a ';': ctest would split it into two tests that run nothing
# (tests/check_test_names.sh).
add_test(NAME unit_test_names_reach_ctest
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_test_names.sh $<TARGET_FILE:propdune_tests>)
set_tests_properties(unit_test_names_reach_ctest PROPERTIES LABELS unit)

# The module graph (cmake/ModuleGraph.cmake, drawn in docs/modules.md): no file of a module includes
# a header of a module it may not use; and the check itself names such an include (a two-module
# tree in tests/data/module-graph-bad whose lower module includes the upper one).
add_test(NAME module_dependencies
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_module_dependencies.cmake)
add_test(NAME module_dependencies_names_a_wrong_include
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/data/module-graph-bad
                 -DGRAPH=${CMAKE_CURRENT_SOURCE_DIR}/data/module-graph-bad/graph.cmake
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_module_dependencies.cmake)
set_tests_properties(module_dependencies_names_a_wrong_include PROPERTIES
  PASS_REGULAR_EXPRESSION "src/low/low.cpp:2: low includes propdune/high/high.hpp: low may not use high")
set_tests_properties(module_dependencies module_dependencies_names_a_wrong_include PROPERTIES LABELS unit)

# CLI smoke tests (bash scripts in tests/cli/, label "cli"): help/version, every example and
# validation case end to end (one simulate each), and every bad case file.
add_test(NAME cli_help COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/help.sh $<TARGET_FILE:propdune>
         ${PROJECT_VERSION})
add_test(NAME cli_bad_cases COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_cases.sh $<TARGET_FILE:propdune>
         ${CMAKE_CURRENT_SOURCE_DIR}/data/bad)
set_tests_properties(cli_help cli_bad_cases PROPERTIES LABELS cli TIMEOUT 60)
file(GLOB PROPDUNE_CLI_CASES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*.toml
     ${PROJECT_SOURCE_DIR}/validation/*.toml)
foreach(case_file IN LISTS PROPDUNE_CLI_CASES)
  get_filename_component(case_name ${case_file} NAME_WE)
  add_test(NAME cli_case_${case_name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/example.sh
           $<TARGET_FILE:propdune> ${case_file})
  set_tests_properties(cli_case_${case_name} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()

# Command scripts tests/cli/cmd_*.sh (label cli): each is called with the binary and the
# project's source folder.
file(GLOB PROPDUNE_CMD_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_*.sh)
foreach(script IN LISTS PROPDUNE_CMD_SCRIPTS)
  get_filename_component(script_name ${script} NAME_WE)
  add_test(NAME cli_${script_name} COMMAND bash ${script} $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${script_name} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()

# The generated case-file reference in docs/ must match the declarations (regenerate with
# `build/bin/propdune reference > docs/case-file.md`).
add_test(NAME docs_case_file_reference_up_to_date
         COMMAND bash -c "diff <($<TARGET_FILE:propdune> reference) ${PROJECT_SOURCE_DIR}/docs/case-file.md")
set_tests_properties(docs_case_file_reference_up_to_date PROPERTIES LABELS cli)

# `propdune validate --quick` (label validation; 83 s on 2 cores): every reference file
# of validation/references/ against its suite in the bounded forms, the report in the build
# folder. The full forms (`validate --full`, about an hour) are run by hand (README).
add_test(NAME validation_quick
         COMMAND $<TARGET_FILE:propdune> validate --quick --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/validation-quick)
set_tests_properties(validation_quick PROPERTIES LABELS validation TIMEOUT 1800)

# Peer check against LIGGGHTS (label peer; run when `liggghts` is on the PATH, skipped otherwise):
# the same small collapse test in both engines, without and with rolling resistance
# (tests/peer/collapse.sh; about a minute each).
add_test(NAME peer_collapse_liggghts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/collapse.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR} none)
add_test(NAME peer_collapse_liggghts_cdt
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/collapse.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR}
                 constant-torque)
# The bounce test in both engines, at the case's pw restitution (0.6) and at 0.24: the
# restitution within 1 % (tests/peer/bounce.sh; a few seconds each).
add_test(NAME peer_bounce_liggghts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/bounce.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR})
add_test(NAME peer_bounce_liggghts_e024
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/bounce.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR} 0.24)
# `calibrate repose-sweep --engine liggghts` on 2 ranks against the same sweep in propdune's engine
# (tests/peer/sweep.sh; about a minute).
add_test(NAME peer_sweep_liggghts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/sweep.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR})
# The tilt test in both engines, at the case's pw mu_s (0.1944) and at 0.45: mu_s within 1 %
# (tests/peer/tilt.sh; under a minute each).
add_test(NAME peer_tilt_liggghts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/tilt.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR})
add_test(NAME peer_tilt_liggghts_mu045
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/tilt.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR} 0.45)
# The rolling test in both engines, at the case's pw mu_r (6.5e-4) and at 0.005: mu_r within 1 %
# (tests/peer/roll.sh; a few seconds each).
add_test(NAME peer_roll_liggghts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/roll.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR})
add_test(NAME peer_roll_liggghts_mur0005
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/peer/roll.sh $<TARGET_FILE:propdune> ${PROJECT_SOURCE_DIR} 0.005)
set_tests_properties(peer_collapse_liggghts peer_collapse_liggghts_cdt peer_bounce_liggghts peer_bounce_liggghts_e024
                     peer_sweep_liggghts peer_tilt_liggghts peer_tilt_liggghts_mu045 peer_roll_liggghts
                     peer_roll_liggghts_mur0005 PROPERTIES LABELS peer TIMEOUT 900 SKIP_RETURN_CODE 77)
