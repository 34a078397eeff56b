# Fault tests: kill, stop, garbage, rogue publishers. Each its own network namespace and
# DDS domain; one at a time (RESOURCE_LOCK), bounded by TIMEOUT and stopping by themselves.
set(AERO_FAULT_TESTS kill_active nan_command rogue_commands kill_estimator stop_and_rejoin
    restart_controller late_controller interrupt stall_recorder stall_estimator stall_active
    stall_past_hold_limit second_writer)
set(domain 40)
foreach(t ${AERO_FAULT_TESTS})
  add_test(NAME fault.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(fault.${t} PROPERTIES
    LABELS fault TIMEOUT 240 RESOURCE_LOCK dds
    ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR};AERO_DOMAIN_ID=${domain}")
  math(EXPR domain "${domain} + 1")
endforeach()
# The real-time ones judge deadlines of a period or two: they run alone, never beside the unit
# tests that take both cores: beside them, a CI run once had two holds past the limit that the
# test did not make. A test still asserts only what holds whatever the machine adds.
set_tests_properties(fault.kill_estimator fault.late_controller fault.stall_active
  fault.stall_estimator fault.stall_past_hold_limit fault.stop_and_rejoin PROPERTIES RUN_SERIAL TRUE)
