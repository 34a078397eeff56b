# Multi-process tests over real Fast DDS. Each run lives in its own network namespace and DDS
# domain; they share the CPU, so they never run at the same time (RESOURCE_LOCK).
set(AERO_INTEGRATION_TESTS lockstep_deterministic dds_equals_inprocess bad_input
    stop_leaves_nothing recover hil_loop lockstep_repeat operator_tools self_tuning
    identified_plant bound_and_tune waiting_for_peers readme_outputs data_sharing json_schemas
    run_plan)
set(domain 10)
foreach(t ${AERO_INTEGRATION_TESTS})
  add_test(NAME integration.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(integration.${t} PROPERTIES
    LABELS integration TIMEOUT 900 RESOURCE_LOCK dds
    ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR};AERO_DOMAIN_ID=${domain}")
  math(EXPR domain "${domain} + 1")
endforeach()
# DESIGN.md's layer diagram against the build's graph: configures of its own in scratch
# directories, no DDS.
add_test(NAME integration.layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh)
set_tests_properties(integration.layers PROPERTIES LABELS integration TIMEOUT 600
  ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR}")
