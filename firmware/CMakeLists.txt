# The firmware project: the protocol agent and the portable core (static libraries), the simulated robot
# (libhumanoid_sim.so, loaded in-process by the workbench) and the real-time POSIX executable
# (humanoid_posix). scikit-build-core builds it with source-dir = firmware and installs the
# artefacts into the wheel's firmware_bridge/_native.
#
#   cmake -S firmware -B build/dev -DCMAKE_BUILD_TYPE=RelWithDebInfo && cmake --build build/dev
#   cmake -S firmware -B build/ctest -DFW_BUILD_TESTS=ON ... && ctest --test-dir build/ctest
cmake_minimum_required(VERSION 3.15)
project(humanoid_firmware LANGUAGES C)

option(FW_BUILD_TESTS "Build the CTest unit tests (needs cmocka; adds ASan/UBSan)" OFF)
# host: the simulator library and the POSIX program (the default). cortex_m: a bare-metal image
# (with -DCMAKE_TOOLCHAIN_FILE=platform/cortex_m/arm-none-eabi.cmake), built by that directory.
set(FW_PLATFORM "host" CACHE STRING "Which platform to build: host or cortex_m")
set_property(CACHE FW_PLATFORM PROPERTY STRINGS host cortex_m)
if(NOT FW_PLATFORM STREQUAL "host" AND NOT FW_PLATFORM STREQUAL "cortex_m")
  message(FATAL_ERROR "FW_PLATFORM must be host or cortex_m, not '${FW_PLATFORM}'")
endif()
if(FW_PLATFORM STREQUAL "cortex_m" AND FW_BUILD_TESTS)
  message(FATAL_ERROR "FW_BUILD_TESTS runs on the host: configure it with FW_PLATFORM=host")
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
# Host images are shared libraries or link with them, so all code is position-independent
# there; a bare-metal image has no loader, and PIC code would read its globals through an
# uninitialised GOT.
if(NOT FW_PLATFORM STREQUAL "cortex_m")
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
# Only the fwsim_ API leaves the shared library; everything else stays internal (it is still
# in .symtab and DWARF, which is all the workbench needs).
set(CMAKE_C_VISIBILITY_PRESET hidden)

set(FW_AGENT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent)
set(FW_CORE_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/core)
set(FW_NATIVE_DIR ${CMAKE_BINARY_DIR}/native)
set(FW_VECTORS_FILE ${CMAKE_CURRENT_SOURCE_DIR}/../tests/vectors/frames.txt)
file(MAKE_DIRECTORY ${FW_NATIVE_DIR})

# Full debug info whatever the build type: the workbench reads the firmware's own DWARF.
add_compile_options(-g -Wall -Wextra -Werror)

if(FW_BUILD_TESTS)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=address,undefined")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=address,undefined")
  check_c_source_compiles("int main(void) { return 0; }" FW_HAVE_SANITIZERS)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(FW_HAVE_SANITIZERS)
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address,undefined)
  else()
    message(WARNING "ASan/UBSan not available: the unit tests run without sanitizers")
  endif()
  enable_testing()
endif()

# --- the agent: the protocol side, humanoid-free (framing, dispatch, memory, parameters, log,
# status, streaming, the cycle scheduler) -------------------------------------------------------
add_subdirectory(agent)

# --- the humanoid's core on top of it: start-up, main loop, the core's own parameters ---------
add_library(fw_core STATIC core/fw_devices.c core/fw_main.c)
target_include_directories(fw_core PUBLIC ${FW_CORE_INCLUDE_DIR})
target_compile_options(fw_core PRIVATE -Wpedantic)
# The agent's handshake sends fw_identity, which fw_main.c defines for the humanoid.
target_link_libraries(fw_core PUBLIC fw_agent)

# Modules written alongside the core, each with its own CMakeLists (and tests).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/drivers/CMakeLists.txt)
  add_subdirectory(drivers)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/control/CMakeLists.txt)
  add_subdirectory(control)
endif()
# The robot layer (joints, servo buses, IMU) that the application modules build on.
add_subdirectory(robot)

# The application modules every image starts (robot layer, motion), in cycle order.
add_subdirectory(app)

if(FW_PLATFORM STREQUAL "cortex_m")
  add_subdirectory(platform/cortex_m)
  return()
endif()

# --- code shared by the host platforms --------------------------------------------------------
add_library(fw_host STATIC
  platform/host/host_devices.c
  platform/host/host_image.c
  platform/host/host_ring.c
  platform/host/host_storage.c
)
target_include_directories(fw_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/platform/host)
target_link_libraries(fw_host PUBLIC fw_core)

function(fw_link_modules target)
  foreach(lib fw_app fw_drivers fw_control)
    if(TARGET ${lib})
      target_link_libraries(${target} PRIVATE ${lib})
    endif()
  endforeach()
endfunction()

# LANG=C keeps the map file's headings in English for the workbench's map parser.
set(FW_LINK_LAUNCHER "env LC_ALL=C LANG=C")

# --- the simulated robot ----------------------------------------------------------------------
add_library(humanoid_sim SHARED platform/sim/fwsim.c)
target_include_directories(humanoid_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/platform/sim)
fw_link_modules(humanoid_sim)
target_link_libraries(humanoid_sim PRIVATE fw_host fw_core)
target_link_options(humanoid_sim PRIVATE
  -Wl,--build-id=sha1 -Wl,-Map=${FW_NATIVE_DIR}/libhumanoid_sim.map -Wl,--no-undefined)
set_target_properties(humanoid_sim PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${FW_NATIVE_DIR}
  RULE_LAUNCH_LINK "${FW_LINK_LAUNCHER}")

# --- the real-time POSIX program --------------------------------------------------------------
add_executable(humanoid_posix platform/posix/posix_main.c)
fw_link_modules(humanoid_posix)
target_link_libraries(humanoid_posix PRIVATE fw_host fw_core)
# Non-PIE, so the ELF's addresses are the run-time addresses (load bias 0).
target_compile_options(humanoid_posix PRIVATE -fno-pie)
target_link_options(humanoid_posix PRIVATE
  -no-pie -Wl,--build-id=sha1 -Wl,-Map=${FW_NATIVE_DIR}/humanoid_posix.map)
set_target_properties(humanoid_posix PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${FW_NATIVE_DIR}
  RULE_LAUNCH_LINK "${FW_LINK_LAUNCHER}")

install(TARGETS humanoid_sim LIBRARY DESTINATION firmware_bridge/_native)
install(TARGETS humanoid_posix RUNTIME DESTINATION firmware_bridge/_native)
install(FILES ${FW_NATIVE_DIR}/libhumanoid_sim.map ${FW_NATIVE_DIR}/humanoid_posix.map
        DESTINATION firmware_bridge/_native)

if(FW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
