# CTest unit tests of the firmware core and the host platforms (cmocka, ASan/UBSan when
# available). Enabled with -DFW_BUILD_TESTS=ON from the firmware's top CMakeLists.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(CMOCKA QUIET IMPORTED_TARGET cmocka)
endif()
if(TARGET PkgConfig::CMOCKA)
  set(FW_CMOCKA PkgConfig::CMOCKA)
else()
  find_library(FW_CMOCKA_LIB cmocka)
  find_path(FW_CMOCKA_INCLUDE cmocka.h)
  if(NOT FW_CMOCKA_LIB OR NOT FW_CMOCKA_INCLUDE)
    message(FATAL_ERROR "FW_BUILD_TESTS=ON needs cmocka: install libcmocka-dev "
                        "(apt-get install -y libcmocka-dev) or configure with -DFW_BUILD_TESTS=OFF")
  endif()
  add_library(fw_cmocka INTERFACE)
  target_link_libraries(fw_cmocka INTERFACE ${FW_CMOCKA_LIB})
  target_include_directories(fw_cmocka INTERFACE ${FW_CMOCKA_INCLUDE})
  set(FW_CMOCKA fw_cmocka)
endif()

# A fake platform in memory: fake time, RAM storage, byte FIFOs, chosen memory regions.
add_library(fw_test_support STATIC test_platform.c)
target_link_libraries(fw_test_support PUBLIC fw_host fw_core ${FW_CMOCKA})
target_include_directories(fw_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

function(fw_core_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE fw_test_support)
  add_test(NAME core.${name} COMMAND ${name} ${ARGN})
  set_tests_properties(core.${name} PROPERTIES TIMEOUT 120)
endfunction()

fw_core_test(test_frame ${FW_VECTORS_FILE})
fw_core_test(test_frame_fuzz)
fw_core_test(test_param)
fw_core_test(test_sched)
fw_core_test(test_mem)
fw_core_test(test_proto)
fw_core_test(test_stream)

# The built artefacts themselves: the simulator library through its C API, and the POSIX
# executable over a real TCP socket and a real pseudo-terminal.
add_executable(test_sim test_sim.c)
target_link_libraries(test_sim PRIVATE humanoid_sim ${FW_CMOCKA} ${CMAKE_DL_LIBS})
target_include_directories(test_sim PRIVATE ${FW_AGENT_DIR})
target_sources(test_sim PRIVATE ${FW_AGENT_DIR}/frame.c ${FW_AGENT_DIR}/crc16.c)
add_test(NAME platform.test_sim COMMAND test_sim ${CMAKE_CURRENT_BINARY_DIR}
         ${FW_NATIVE_DIR}/libhumanoid_sim.map)
set_tests_properties(platform.test_sim PROPERTIES TIMEOUT 120)

add_executable(test_posix test_posix.c)
target_link_libraries(test_posix PRIVATE fw_core ${FW_CMOCKA})
add_test(NAME platform.test_posix COMMAND test_posix $<TARGET_FILE:humanoid_posix>
         ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(platform.test_posix PROPERTIES TIMEOUT 120)
