# DDS-Security over real Fast DDS: a lab made by `tools/aero secure init` in the test's own
# directory, the loop started by the launcher in a private network namespace, and a participant
# that is not ours (aero_rogue, from the IDL types and Fast DDS alone) with or without a
# certificate. One at a time (RESOURCE_LOCK), each its own DDS domain.
add_executable(aero_rogue aero_rogue.cc)
target_link_libraries(aero_rogue PRIVATE aero_msgs aero_cli)
set_target_properties(aero_rogue PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

set(AERO_SECURE_TESTS secure_init secure_refusals secure_run secure_attacks)
set(domain 60)
foreach(t ${AERO_SECURE_TESTS})
  add_test(NAME secure.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(secure.${t} PROPERTIES
    LABELS secure TIMEOUT 600 RESOURCE_LOCK dds
    ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR};AERO_DOMAIN_ID=${domain};AERO_ROGUE=$<TARGET_FILE:aero_rogue>")
  math(EXPR domain "${domain} + 1")
endforeach()
