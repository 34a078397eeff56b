# The HIL backend against an emulated AERO: libaero_hil_emulator.so exports the Quanser HIL C
# functions and is loaded by the backend with dlopen, as the SDK's libhil.so would be.
# The emulator links the model and estimation layers, which need no protobuf (a second copy
# of the project's generated descriptors in one process would abort).
foreach(variant aero_hil_emulator aero_hil_emulator_missing)
  add_library(${variant} SHARED hil_emulator.cc)
  target_include_directories(${variant} PRIVATE ${PROJECT_SOURCE_DIR}/services/plant/hil)
  target_link_libraries(${variant} PRIVATE aero_model aero_estimation)
  set_target_properties(${variant} PROPERTIES CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_link_options(${variant} PRIVATE -Wl,-Bsymbolic -Wl,--no-undefined)
endforeach()
# A wrong library: everything but hil_write_digital.
target_compile_definitions(aero_hil_emulator_missing PRIVATE AERO_HIL_EMU_WITHOUT_WRITE_DIGITAL)

# A small loop on the HIL backend, for the signal test (a process is stopped by SIGTERM).
add_executable(aero_hil_drive hil_drive.cc)
target_link_libraries(aero_hil_drive PRIVATE aero_hil_backend aero_cli)

file(GLOB HIL_TEST_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${HIL_TEST_SRCS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE aero_hil_backend GTest::gtest_main)
  add_dependencies(${name} aero_hil_emulator aero_hil_emulator_missing aero_hil_drive)
  target_compile_definitions(${name} PRIVATE
    AERO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config"
    AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AERO_HIL_EMULATOR="$<TARGET_FILE:aero_hil_emulator>"
    AERO_HIL_EMULATOR_MISSING="$<TARGET_FILE:aero_hil_emulator_missing>"
    AERO_HIL_DRIVE="$<TARGET_FILE:aero_hil_drive>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS hil)
endforeach()
