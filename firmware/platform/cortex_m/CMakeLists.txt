# The humanoid firmware on a Cortex-M3 (QEMU mps2-an385): the generic board (board.cmake:
# startup, vector table, interrupt-driven UARTs, SysTick cycle timer, storage) plus the
# humanoid's devices, the two half-duplex servo buses and the ADC-rate timer (cm_main.c,
# cm_servo_bus.c). Built only when FW_PLATFORM is cortex_m, with the toolchain file beside this
# one; the top-level project supplies fw_core and fw_app (and fw_drivers / fw_control).
#
#   cmake -S firmware -B build/cortex_m -DFW_PLATFORM=cortex_m \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/platform/cortex_m/arm-none-eabi.cmake
#   cmake --build build/cortex_m     # -> build/cortex_m/humanoid_cortex_m.elf and .map
include(${CMAKE_CURRENT_SOURCE_DIR}/board.cmake)

set(CM_ELF_NAME humanoid_cortex_m)
add_executable(${CM_ELF_NAME} cm_main.c cm_servo_bus.c cm_hil.c)
target_include_directories(${CM_ELF_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(lib fw_app fw_robot fw_drivers fw_control)
  if(TARGET ${lib})
    target_link_libraries(${CM_ELF_NAME} PRIVATE ${lib})
  endif()
endforeach()
target_link_libraries(${CM_ELF_NAME} PRIVATE fw_cm_board fw_core)
# The image lands at the top of the build directory, where firmware_bridge.qemu looks for it.
fw_cm_link(${CM_ELF_NAME} ${CMAKE_BINARY_DIR})
