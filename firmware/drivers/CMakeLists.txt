# Servo bus drivers: the Dynamixel protocol 1.0 bus master (dxl_*). Portable C99, no heap,
# no OS calls; the platform supplies a dxl_port_t.
add_library(fw_drivers STATIC dxl_packet.c dxl_bus.c)
target_include_directories(fw_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(fw_drivers PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(fw_drivers PRIVATE -Wall -Wextra -Werror)

if(FW_BUILD_TESTS)
  find_package(cmocka CONFIG REQUIRED)
  foreach(name dxl_packet dxl_bus)
    add_executable(test_${name} tests/test_${name}.c tests/sim_port.c)
    target_link_libraries(test_${name} PRIVATE fw_drivers ${CMOCKA_LIBRARIES})
    target_include_directories(test_${name} PRIVATE ${CMOCKA_INCLUDE_DIR} tests)
    set_target_properties(test_${name} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
    target_compile_options(test_${name} PRIVATE -Wall -Wextra -Werror)
    add_test(NAME drivers.${name} COMMAND test_${name})
  endforeach()
endif()
