# Offline command-line tools behind `tools/aero <command>`: each tools/cli/aero_<command>.cc
# becomes build/tools/cli/aero_<command> (target tool_<command>), which tools/aero runs.
file(GLOB CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aero_*.cc)
# No config path is compiled in (aero/cli/config_dir.h): a tool finds etc/aero beside its
# folder, this link to deploy/config, as a service finds build/etc/aero beside build/bin.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/tools/etc)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy/config ${PROJECT_BINARY_DIR}/tools/etc/aero SYMBOLIC)
foreach(src ${CLI_SRCS})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "aero_" "tool_" target ${name})
  add_executable(${target} ${src})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name})
  target_link_libraries(${target} PRIVATE aero_cli aero_config)
  add_dependencies(programs ${target})
endforeach()
# What each tool uses beyond the configuration.
target_link_libraries(tool_bound PRIVATE aero_tuner aero_report)
target_link_libraries(tool_bench_core PRIVATE aero_sim aero_loop aero_studies aero_sysid)
target_link_libraries(tool_design PRIVATE aero_control aero_report)
target_link_libraries(tool_estimate PRIVATE aero_studies)
target_link_libraries(tool_export PRIVATE aero_msgs aero_log aero_util)
target_link_libraries(tool_pingpong PRIVATE aero_dds aero_report)
target_link_libraries(tool_simulate PRIVATE aero_sim aero_util aero_report)
target_link_libraries(tool_sysid PRIVATE aero_sysid)
target_link_libraries(tool_table PRIVATE aero_tuner aero_studies aero_util aero_report)
target_link_libraries(tool_tune PRIVATE aero_tuner aero_report)
# The published outputs' strict reader.
target_link_libraries(tool_json_check PRIVATE aero_report)
target_link_libraries(tool_predict PRIVATE aero_sysid)
target_link_libraries(tool_plan PRIVATE aero_plan aero_report)
target_sources(tool_export PRIVATE mcap_export.cc)
target_sources(tool_table PRIVATE table_report.cc)
