# The functional core, one library per layer. Plain C++ over Eigen and Protobuf: no DDS, no
# I/O in the loop. Each layer sees only the headers of the layers it links: its folder is on
# the include path as aero/<layer>/ through a layer-private root in the build tree, so an
# include that runs back up the layers fails to compile, and a link that does fails to link.
#
#   model ← scenario, control, estimation, loop ← scoring ← sim ← config ← studies, sysid
#   control ← tuning (the self-tuning controller) ← config
#   log (the run log), util (CSV, plots)          dds (in ../common/dds: wire ↔ core)
#   secure (DDS-Security files and their checks) ← dds
#   model, scenario ← bound (the performance bound: an optimiser, no controller)
#   config, sim, bound ← tuner (cases, anchored bounds, the offline tuner)

# aero_layer(NAME DIR SOURCES... DEPENDS targets...): library aero_<NAME> from DIR's files,
# its headers reachable as "aero/<NAME>/x.h" by whoever links it.
function(aero_layer name)
  cmake_parse_arguments(L "" "DIR" "SOURCES;DEPENDS" ${ARGN})
  if(NOT L_DIR)
    set(L_DIR ${CMAKE_CURRENT_SOURCE_DIR}/${name})
  endif()
  set(root ${PROJECT_BINARY_DIR}/include/${name})
  file(MAKE_DIRECTORY ${root}/aero)
  file(CREATE_LINK ${L_DIR} ${root}/aero/${name} SYMBOLIC)
  if(L_SOURCES)
    add_library(aero_${name} STATIC ${L_SOURCES})
    target_include_directories(aero_${name} PUBLIC ${root})
    target_link_libraries(aero_${name} PUBLIC ${L_DEPENDS})
    set_target_properties(aero_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(aero_${name} INTERFACE)
    target_include_directories(aero_${name} INTERFACE ${root})
    target_link_libraries(aero_${name} INTERFACE ${L_DEPENDS})
  endif()
endfunction()

# Sources of a layer: every .cc of its folder but those listed after EXCEPT.
function(aero_sources out dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc)
  set(${out} ${srcs} PARENT_SCOPE)
endfunction()

# Schemas (config, log record, summary): generated as aero/config/<name>.pb.h.
set(PROTO_SRC_ROOT ${PROJECT_BINARY_DIR}/proto_src)
set(PROTO_GEN ${PROJECT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${PROTO_SRC_ROOT}/aero ${PROTO_GEN})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/config ${PROTO_SRC_ROOT}/aero/config SYMBOLIC)
set(PROTOS aero_config control_tuning log_record summary estimation hil)
set(PROTO_SRCS)
foreach(p ${PROTOS})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/config/${p}.proto)
  add_custom_command(
    OUTPUT ${PROTO_GEN}/aero/config/${p}.pb.cc ${PROTO_GEN}/aero/config/${p}.pb.h
    COMMAND protobuf::protoc --cpp_out=${PROTO_GEN} -I ${PROTO_SRC_ROOT}
            ${PROTO_SRC_ROOT}/aero/config/${p}.proto
    DEPENDS ${src}
    COMMENT "protoc ${p}.proto")
  list(APPEND PROTO_SRCS ${PROTO_GEN}/aero/config/${p}.pb.cc)
endforeach()
add_library(aero_proto STATIC ${PROTO_SRCS})
target_include_directories(aero_proto PUBLIC ${PROTO_GEN})
target_link_libraries(aero_proto PUBLIC protobuf::libprotobuf)
target_compile_options(aero_proto PRIVATE -w)
set_target_properties(aero_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

foreach(layer model scenario bound control tuning estimation loop scoring sim log util config studies sysid tuner)
  aero_sources(${layer}_SRCS ${layer})
endforeach()
aero_layer(model SOURCES ${model_SRCS} DEPENDS Eigen3::Eigen)
aero_layer(scenario SOURCES ${scenario_SRCS} DEPENDS aero_model)
aero_layer(bound SOURCES ${bound_SRCS} DEPENDS aero_model aero_scenario)
aero_layer(control SOURCES ${control_SRCS} DEPENDS aero_model)
# The self-tuning controller: online identification and re-design over the controllers.
aero_layer(tuning SOURCES ${tuning_SRCS} DEPENDS aero_control Threads::Threads)
aero_layer(estimation SOURCES ${estimation_SRCS} DEPENDS aero_model)
aero_layer(loop SOURCES ${loop_SRCS} DEPENDS aero_model)
aero_layer(scoring SOURCES ${scoring_SRCS} DEPENDS aero_scenario aero_proto)
aero_layer(sim SOURCES ${sim_SRCS} DEPENDS aero_control aero_estimation aero_loop aero_scoring)
# zlib: the run log's per-record CRC-32 and the MCAP export's (common/log/mcap_writer.h).
# The IDL itself is every channel's schema (log/loop_channels.h: encoding omgidl, messages as
# their CDR bytes), for the MCAP export and the live Foxglove server: the IDL stays the only
# definition.
file(READ ${PROJECT_SOURCE_DIR}/idl/aero.idl AERO_IDL_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/aero.idl)
configure_file(log/aero_idl_text.cc.in ${CMAKE_CURRENT_BINARY_DIR}/aero_idl_text.cc @ONLY)
aero_layer(log SOURCES ${log_SRCS} ${CMAKE_CURRENT_BINARY_DIR}/aero_idl_text.cc
           DEPENDS aero_proto aero_util ZLIB::ZLIB)
aero_layer(util SOURCES ${util_SRCS} DEPENDS aero_model Threads::Threads)  # the rig's ranges for data checks
aero_layer(config SOURCES ${config_SRCS}
           DEPENDS aero_proto aero_model aero_scenario aero_control aero_tuning aero_estimation)
aero_layer(studies SOURCES ${studies_SRCS} DEPENDS aero_config aero_sim aero_util)
aero_layer(sysid SOURCES ${sysid_SRCS} DEPENDS aero_config aero_sim aero_util)
# The offline tuner and what the table, the bound and the tuner share: cases, runs, anchored
# bounds, the search over a controller family's weights.
aero_layer(tuner SOURCES ${tuner_SRCS} DEPENDS aero_config aero_sim aero_bound aero_util)

# The command-line kit of every program and tool (options, --help, checked numbers) and the one
# config-directory resolver: no DDS.
aero_layer(cli SOURCES cli/args.cc cli/config_dir.cc DEPENDS aero_config)

# Foxglove's live protocol and the rig's 3D scene in Foxglove's schemas: pure, JSON by Debian's
# nlohmann-json (header-only), no socket (services/watch serves them).
find_package(nlohmann_json 3 REQUIRED)
aero_sources(foxglove_SRCS foxglove)
aero_layer(foxglove SOURCES ${foxglove_SRCS} DEPENDS nlohmann_json::nlohmann_json)

# DDS-Security material: the lab's files and their checks (OpenSSL), no DDS.
aero_sources(secure_SRCS secure)
aero_layer(secure SOURCES ${secure_SRCS} DEPENDS OpenSSL::Crypto)

# The DDS layer: participants with the loopback profile (and DDS-Security when asked), QoS per
# topic, wire ↔ core types.
aero_sources(dds_SRCS dds)
aero_layer(dds SOURCES ${dds_SRCS}
           DEPENDS aero_msgs aero_control aero_estimation aero_scenario aero_loop aero_secure
                   spdlog::spdlog)
