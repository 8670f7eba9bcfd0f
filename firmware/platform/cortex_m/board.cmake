# fw_cm_board: the generic part of the mps2-an385 board (QEMU's Cortex-M3), shared by the humanoid
# image and firmware/examples/minimal: reset path and vector table, interrupt masking, the
# interrupt-driven CMSDK UART with its rings, SysTick cycle tick and free-running clocks, RAM
# parameter storage, build-id and memory regions from the linker script, the C library's hooks.
# An OBJECT library, so the vector table (which nothing references by name) is always linked.
# The image links it together with fw_agent and CM_LINKER_SCRIPT:
#   include(path/to/firmware/platform/cortex_m/board.cmake)
#   target_link_libraries(my_image PRIVATE fw_cm_board fw_agent)
#   fw_cm_link(my_image ${CMAKE_CURRENT_BINARY_DIR})   # -> my_image.elf and my_image.map there
if(NOT TARGET fw_cm_board)
  set(CM_BOARD_DIR ${CMAKE_CURRENT_LIST_DIR})
  set(CM_LINKER_SCRIPT ${CM_BOARD_DIR}/mps2_an385.ld)
  add_library(fw_cm_board OBJECT
    ${CM_BOARD_DIR}/cm_image.c
    ${CM_BOARD_DIR}/cm_irq.c
    ${CM_BOARD_DIR}/cm_ring.c
    ${CM_BOARD_DIR}/cm_startup.c
    ${CM_BOARD_DIR}/cm_storage.c
    ${CM_BOARD_DIR}/cm_syscalls.c
    ${CM_BOARD_DIR}/cm_timer.c
    ${CM_BOARD_DIR}/cm_uart.c
  )
  target_include_directories(fw_cm_board PUBLIC ${CM_BOARD_DIR})
  target_link_libraries(fw_cm_board PUBLIC fw_agent)

  # Link an image for the board: the linker script, a build-id, a map file beside the ELF
  # (the workbench reads both), and the size of what was linked.
  function(fw_cm_link target out_dir)
    target_link_options(${target} PRIVATE
      -T${CM_LINKER_SCRIPT}
      -Wl,--build-id=sha1
      -Wl,-Map=${out_dir}/${target}.map
      -Wl,--no-warn-rwx-segments)
    set_target_properties(${target} PROPERTIES
      SUFFIX .elf
      RUNTIME_OUTPUT_DIRECTORY ${out_dir}
      LINK_DEPENDS ${CM_LINKER_SCRIPT}
      # LANG=C keeps the map file's headings in English for the workbench's map parser.
      RULE_LAUNCH_LINK "env LC_ALL=C LANG=C")
    add_custom_command(TARGET ${target} POST_BUILD
      COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${target}>
      VERBATIM)
  endfunction()
endif()
