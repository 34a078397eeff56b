# Deployment (README, "Deploying"): the build installed to a temporary prefix and run from
# there, as systemd units, as compose services and on three hosts. Each test makes its own
# mount and network namespaces (a private /dev/shm, its own "hosts"), so they need no domain
# of their own; one at a time all the same (RESOURCE_LOCK): they share the two cores.
set(AERO_DEPLOY_TESTS install_run systemd_units systemd_loop compose_run multihost)
foreach(t ${AERO_DEPLOY_TESTS})
  add_test(NAME deploy.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(deploy.${t} PROPERTIES
    LABELS deploy TIMEOUT 600 RESOURCE_LOCK dds
    ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
