# IDL is the only definition of the wire types. fastddsgen runs at build time; its output
# lives in the build tree (as aero/msg/aero.h) and is never committed.
set(GEN_ROOT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(GEN_DIR ${GEN_ROOT}/aero/msg)
set(GEN_SRCS ${GEN_DIR}/aero.cxx ${GEN_DIR}/aeroPubSubTypes.cxx)
set(GEN_HDRS ${GEN_DIR}/aero.h ${GEN_DIR}/aeroPubSubTypes.h)
add_custom_command(
  OUTPUT ${GEN_SRCS} ${GEN_HDRS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}
  COMMAND ${FASTDDSGEN} -d ${GEN_DIR} -replace ${CMAKE_CURRENT_SOURCE_DIR}/aero.idl > /dev/null
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aero.idl
  COMMENT "fastddsgen aero.idl")
add_library(aero_msgs STATIC ${GEN_SRCS})
set_target_properties(aero_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(aero_msgs PRIVATE -w)
target_include_directories(aero_msgs PUBLIC ${GEN_ROOT})
target_link_libraries(aero_msgs PUBLIC fastrtps fastcdr)
