# fw_agent: the protocol side of a firmware as a static library (C99, no heap, no floating point
# of its own, no platform code). Add it to any CMake project with
#   add_subdirectory(path/to/firmware/agent fw_agent)  and  target_link_libraries(app fw_agent)
# or compile the .c files below into the firmware with this directory on the include path.
cmake_minimum_required(VERSION 3.15)
project(fw_agent LANGUAGES C)

if(NOT TARGET fw_agent)
  add_library(fw_agent STATIC
    agent.c
    crc16.c
    frame.c
    fw_platform.c
    log.c
    mem.c
    mem_cmd.c
    param.c
    param_cmd.c
    proto.c
    sched.c
    status.c
    stream.c
  )
  target_include_directories(fw_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(fw_agent PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                             C_EXTENSIONS OFF)
  target_compile_options(fw_agent PRIVATE -Wall -Wextra -Wpedantic)
endif()
