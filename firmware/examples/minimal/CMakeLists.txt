# The minimal example: the agent alone on the mps2-an385 board (QEMU's Cortex-M3).
#
#   cmake -S firmware/examples/minimal -B build/minimal && cmake --build build/minimal
#   workbench qemu --elf build/minimal/minimal.elf --no-gui
#
# The toolchain file (arm-none-eabi-gcc, soft float) is the board's; -DCMAKE_TOOLCHAIN_FILE
# overrides it. The ELF and its map file land in the build directory, side by side, which is
# where the workbench looks for the map.
cmake_minimum_required(VERSION 3.15)
set(FW_DIR ${CMAKE_CURRENT_LIST_DIR}/../..)
if(NOT CMAKE_TOOLCHAIN_FILE)
  set(CMAKE_TOOLCHAIN_FILE ${FW_DIR}/platform/cortex_m/arm-none-eabi.cmake)
endif()
project(fw_minimal LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel)
endif()
# Full debug info whatever the build type: the workbench reads the firmware's DWARF.
add_compile_options(-g -Wall -Wextra -Werror)

add_subdirectory(${FW_DIR}/agent fw_agent)
# The agent's sizes (fw_config.h) for this image, e.g. -DFW_CONFIG="FW_PARAM_MAX=32;FW_MAX_PAYLOAD=256";
# PUBLIC, so the example and the board see the same values as the agent.
set(FW_CONFIG "" CACHE STRING "fw_config.h overrides for the agent, as NAME=VALUE;...")
if(FW_CONFIG)
  target_compile_definitions(fw_agent PUBLIC ${FW_CONFIG})
endif()
include(${FW_DIR}/platform/cortex_m/board.cmake)

add_executable(minimal main.c)
target_link_libraries(minimal PRIVATE fw_cm_board fw_agent m)
fw_cm_link(minimal ${CMAKE_CURRENT_BINARY_DIR})
