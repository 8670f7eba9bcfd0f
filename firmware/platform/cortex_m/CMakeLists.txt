# The firmware on a Cortex-M3 (QEMU mps2-an385): startup, vector table, interrupt-driven UARTs
# for the PC link and two half-duplex servo buses, SysTick cycle timer, ADC-rate timer. Built only when FW_PLATFORM is cortex_m, with the toolchain file beside
# this one; the top-level project supplies fw_core and fw_app (and fw_drivers / fw_control).
#
#   cmake -S firmware -B build/cortex_m -DFW_PLATFORM=cortex_m \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/platform/cortex_m/arm-none-eabi.cmake
#   cmake --build build/cortex_m     # -> build/cortex_m/humanoid_cortex_m.elf and .map
set(CM_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an385.ld)
set(CM_OUTPUT_DIR ${CMAKE_BINARY_DIR})
set(CM_ELF_NAME humanoid_cortex_m)

add_executable(${CM_ELF_NAME}
  cm_image.c
  cm_irq.c
  cm_main.c
  cm_ring.c
  cm_servo_bus.c
  cm_startup.c
  cm_storage.c
  cm_syscalls.c
  cm_timer.c
  cm_uart.c
)
target_include_directories(${CM_ELF_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(lib fw_app fw_robot fw_drivers fw_control)
  if(TARGET ${lib})
    target_link_libraries(${CM_ELF_NAME} PRIVATE ${lib})
  endif()
endforeach()
target_link_libraries(${CM_ELF_NAME} PRIVATE fw_core)
target_link_options(${CM_ELF_NAME} PRIVATE
  -T${CM_LINKER_SCRIPT}
  -Wl,--build-id=sha1
  -Wl,-Map=${CM_OUTPUT_DIR}/${CM_ELF_NAME}.map
  -Wl,--no-warn-rwx-segments)
set_target_properties(${CM_ELF_NAME} PROPERTIES
  SUFFIX .elf
  RUNTIME_OUTPUT_DIRECTORY ${CM_OUTPUT_DIR}
  LINK_DEPENDS ${CM_LINKER_SCRIPT}
  # LANG=C keeps the map file's headings in English for the workbench's map parser.
  RULE_LAUNCH_LINK "env LC_ALL=C LANG=C")
add_custom_command(TARGET ${CM_ELF_NAME} POST_BUILD
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${CM_ELF_NAME}>
  VERBATIM)
