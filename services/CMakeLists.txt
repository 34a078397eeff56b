# One process per folder; each a thin shell over the core's layers, linking only what it uses.
# services/common is the shell they share (options, signals, logging, the run watch), seen as
# aero/service/.
# systemd's notify protocol (common/notify.h) comes from Debian's libsystemd-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
aero_layer(service DIR ${CMAKE_CURRENT_SOURCE_DIR}/common
           SOURCES common/args.cc common/lifecycle.cc common/config_paths.cc common/shadow_prediction.cc common/notify.cc
           DEPENDS aero_cli aero_dds aero_config aero_plan aero_sim spdlog::spdlog PkgConfig::SYSTEMD)
# No config path is compiled in (common/config_paths.h, config_dir): a program finds etc/aero beside
# its bin/. In the build tree that is this link to deploy/config; installed, <prefix>/etc/aero.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/etc)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy/config ${PROJECT_BINARY_DIR}/etc/aero SYMBOLIC)

# The real AERO: the HIL backend on the Quanser HIL C API, loaded with dlopen at run time, so
# nothing of the Quanser SDK is needed to build (services/plant/hil, docs/HIL.md).
file(GLOB HIL_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plant/hil/*.cc)
add_library(aero_hil_backend STATIC ${HIL_SRCS})
target_include_directories(aero_hil_backend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plant/hil)
target_link_libraries(aero_hil_backend PUBLIC aero_config aero_loop spdlog::spdlog ${CMAKE_DL_LIBS})

# aero_service(NAME LIBS...): the program aero_NAME from services/NAME/*.cc.
function(aero_service name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cc)
  add_executable(aero_${name} ${srcs})
  target_link_libraries(aero_${name} PRIVATE aero_service ${ARGN})
  set_target_properties(aero_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  install(TARGETS aero_${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  add_dependencies(programs aero_${name})
endfunction()

aero_service(plant aero_config aero_loop aero_sim aero_hil_backend aero_report)
aero_service(estimator aero_config)
aero_service(controller aero_config)
aero_service(setpoint aero_config)
aero_service(recorder aero_config aero_log aero_scoring aero_sim aero_report)
aero_service(ctl aero_report)
aero_service(topic)
# The live view: a web server (Boost.Beast, header-only from Debian's libboost-dev) and the
# page's files from web/ (uPlot from npm, installed by tools/aero setup).
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
aero_service(watch aero_config aero_sim aero_log aero_foxglove aero_report Boost::boost Threads::Threads)
# The page is found beside the program (share/aero/web), never by a compiled-in path: in the
# build tree a link to web/, installed a copy with uPlot from node_modules (tools/aero setup).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/aero)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/web ${PROJECT_BINARY_DIR}/share/aero/web SYMBOLIC)
install(FILES ${PROJECT_SOURCE_DIR}/web/index.html ${PROJECT_SOURCE_DIR}/web/watch.css
              ${PROJECT_SOURCE_DIR}/web/watch.js DESTINATION ${CMAKE_INSTALL_DATADIR}/aero/web)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/node_modules/uplot/dist/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/aero/web/node_modules/uplot/dist OPTIONAL)
