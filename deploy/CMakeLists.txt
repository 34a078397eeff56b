# `cmake --install build --prefix P` (README, "Deploying"): the programs (services/), and here
# the configs, the DDS profiles, the systemd units, the IDL and the docs.
#
# The configs go to P/etc/aero, beside P/bin, where the programs look first after
# --config-dir and AERO_CONFIG_DIR (services/common/cli.h): relative to the prefix for every
# prefix, so a program installed anywhere finds its own configs and never the build tree's;
# a distribution's /etc/aero is searched last.
# The offline tools (tools/cli) stay in the build tree, behind tools/aero: a lab deploys the loop.
install(DIRECTORY config/ DESTINATION etc/aero)
install(DIRECTORY dds/ DESTINATION etc/aero/dds)

# The units name the prefix's programs and environment file: configured at install time, so
# `--prefix` given to cmake --install (not only CMAKE_INSTALL_PREFIX) is the one written.
set(UNITS aero-plant.service aero-estimator.service aero-controller@.service
          aero-setpoint.service aero-recorder.service)
set(SYSTEMD_SRC ${CMAKE_CURRENT_SOURCE_DIR}/systemd)
install(CODE "
  set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
  set(AERO_CONFDIR \"\${prefix}/etc/aero\")
  set(AERO_BINDIR \"\${prefix}/${CMAKE_INSTALL_BINDIR}\")
  set(AERO_DOCDIR \"\${prefix}/${CMAKE_INSTALL_DOCDIR}\")
  set(units \"\${prefix}/lib/systemd/system\")
  foreach(unit ${UNITS})
    configure_file(${SYSTEMD_SRC}/\${unit}.in \"\${units}/\${unit}\" @ONLY)
    message(STATUS \"Installing: \${units}/\${unit}\")
  endforeach()
  configure_file(${SYSTEMD_SRC}/aero-.service.d/10-aero.conf.in
                 \"\${units}/aero-.service.d/10-aero.conf\" @ONLY)
  configure_file(${SYSTEMD_SRC}/aero.env.in \"\${AERO_CONFDIR}/aero.env\" @ONLY)
  message(STATUS \"Installing: \${AERO_CONFDIR}/aero.env\")
")
install(FILES ${SYSTEMD_SRC}/aero.target DESTINATION lib/systemd/system)
install(FILES ${SYSTEMD_SRC}/aero.sysusers.conf DESTINATION lib/sysusers.d RENAME aero.conf)

install(FILES ${PROJECT_SOURCE_DIR}/idl/aero.idl DESTINATION ${CMAKE_INSTALL_DATADIR}/aero/idl)
# The Foxglove layout of the live view (README, "Foxglove"): plots, the 3D rig, the scoreboard.
install(FILES ${PROJECT_SOURCE_DIR}/deploy/foxglove/aero.json DESTINATION ${CMAKE_INSTALL_DATADIR}/aero/foxglove)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
