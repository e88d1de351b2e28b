# Command-line tests: run the real binary on good and bad input and check
# exit status and the one-line message; exit 77 is a skip (what the test
# needs, e.g. a mount namespace, is missing).
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.sh)
simslam_timeout(timeout 300)
foreach(t ${cli_tests})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${t} $<TARGET_FILE:simslam> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
endforeach()
