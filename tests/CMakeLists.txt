include(GoogleTest)

# Unit tests of the core: one executable per tests/unit/<topic>_test.cc, tests named by
# behaviour, so one area's breakage does not hide another's results.
file(GLOB UNIT_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cc)
foreach(src ${UNIT_SRCS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE aero_config aero_sim aero_studies aero_log aero_util
    GTest::gtest_main)
  if(name MATCHES "^sysid_")
    target_link_libraries(${name} PRIVATE aero_sysid)
  endif()
  target_compile_definitions(${name} PRIVATE
    AERO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config"
    AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AERO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()
# The output kit of every program and tool.
target_link_libraries(report_json_test PRIVATE aero_report)
# The command-line kit of every program and tool.
target_link_libraries(cli_args_test PRIVATE aero_cli)
# The one unit test of a service helper: it needs the DDS message types.
target_link_libraries(setpoint_collector_test PRIVATE aero_service)
# When the setpoint process says its schedule again (a service helper, header only).
target_link_libraries(schedule_resend_test PRIVATE aero_service)
# A process ends when its DDS teardown hangs (the service layer's run_main).
target_link_libraries(bounded_teardown_test PRIVATE aero_service)
# The performance bound's layer, and the tuner's cases and anchored bounds over it.
target_link_libraries(bound_test PRIVATE aero_tuner)
target_link_libraries(tuner_test PRIVATE aero_tuner)
# The self-tuning controller is checked against the bound of its case.
target_link_libraries(self_tuning_test PRIVATE aero_bound)
# The security files' checks (OpenSSL), linked by the DDS layer only.
target_link_libraries(security_files_test PRIVATE aero_secure)
# Which DDS-Security handshake is stuck (a pure class of the same layer).
target_link_libraries(handshake_watch_test PRIVATE aero_secure)
# Which participant id a process may take (the DDS layer's shared-memory ports).
target_link_libraries(shm_ports_test PRIVATE aero_dds)
# How the loop's samples are delivered on one host, and the types data sharing needs bounded.
target_link_libraries(data_sharing_test PRIVATE aero_dds)
target_link_libraries(bounded_types_test PRIVATE aero_dds)
# Every config schema's rules through its loader, the HIL board's too.
target_link_libraries(config_rules_test PRIVATE aero_hil_backend)
# The planner: a run's processes, barrier and grants from its RunConfig.
target_link_libraries(start_barrier_test PRIVATE aero_plan)
target_link_libraries(run_plan_test PRIVATE aero_plan)
# Foxglove's live protocol and the rig's 3D messages (a layer of its own, linked by the watch).
target_link_libraries(foxglove_protocol_test PRIVATE aero_foxglove)

add_subdirectory(integration)
add_subdirectory(hil)
add_subdirectory(fault)
add_subdirectory(security)
add_subdirectory(web)
add_subdirectory(deploy)
