# The web side: the live view in headless Chromium during a real run, the MCAP export read
# back by the MCAP reader from npm, and the live Foxglove server read by Foxglove's own client
# library (@foxglove/ws-protocol). Each needs web/node_modules (tools/aero setup) and
# Chromium (or Node); they run processes over DDS, so never beside another such test (RESOURCE_LOCK).
set(domain 80)
foreach(t watch_page export_mcap foxglove_live)
  add_test(NAME web.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(web.${t} PROPERTIES
    LABELS "web;integration" TIMEOUT 600 RESOURCE_LOCK dds
    ENVIRONMENT "AERO_BUILD_DIR=${PROJECT_BINARY_DIR};AERO_DOMAIN_ID=${domain}")
  math(EXPR domain "${domain} + 1")
endforeach()
