# Offline command-line tools behind `tools/aero <command>`: each tools/cli/aero_<command>.cc
# becomes build/tools/cli/aero_<command> (target tool_<command>), which tools/aero runs.
file(GLOB CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aero_*.cc)
foreach(src ${CLI_SRCS})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "aero_" "tool_" target ${name})
  add_executable(${target} ${src})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name})
  target_link_libraries(${target} PRIVATE aero_config)
  target_compile_definitions(${target} PRIVATE AERO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config")
endforeach()
# What each tool uses beyond the configuration.
target_link_libraries(tool_bound PRIVATE aero_bound aero_sim)
target_link_libraries(tool_bench_core PRIVATE aero_sim aero_loop aero_studies aero_sysid)
target_link_libraries(tool_design PRIVATE aero_control)
target_link_libraries(tool_estimate PRIVATE aero_studies)
target_link_libraries(tool_export PRIVATE aero_msgs aero_log aero_util)
target_link_libraries(tool_pingpong PRIVATE aero_dds)
target_link_libraries(tool_simulate PRIVATE aero_sim aero_util)
target_link_libraries(tool_sysid PRIVATE aero_sysid)
target_link_libraries(tool_table PRIVATE aero_bound aero_sim aero_studies aero_util)
target_link_libraries(tool_predict PRIVATE aero_sysid)
# The MCAP export carries the IDL itself as each channel's schema (encoding omgidl, messages
# as their CDR bytes): Foxglove decodes them with it, and the IDL stays the only definition.
file(READ ${PROJECT_SOURCE_DIR}/idl/aero.idl AERO_IDL_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/aero.idl)
configure_file(aero_idl_text.cc.in ${CMAKE_CURRENT_BINARY_DIR}/aero_idl_text.cc @ONLY)
target_sources(tool_export PRIVATE mcap_export.cc ${CMAKE_CURRENT_BINARY_DIR}/aero_idl_text.cc)
