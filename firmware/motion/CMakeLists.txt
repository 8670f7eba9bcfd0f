# Motion generation (fw_motion): module framework, leg IK, walk, special actions, head paths,
# motion commands. Portable C99, no heap; links the control blocks (balance, attitude, reflex).
add_library(fw_motion STATIC
  motion.c motion_cmd.c ik.c walk.c keyframe.c special_action.c head_path.c stand.c)
target_include_directories(fw_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_motion PUBLIC fw_control fw_core m)
set_target_properties(fw_motion PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(fw_motion PRIVATE -Wall -Wextra -Werror)

# The adapter to the robot layer, apart so that the unit tests can link a stand-in instead.
add_library(fw_motion_io STATIC motion_io.c)
target_link_libraries(fw_motion_io PUBLIC fw_motion fw_robot)
# fw_motion calls the adapter, the adapter uses fw_motion's globals: a cycle of two static
# libraries, which CMake resolves by repeating them on the link line. The unit tests link a
# stand-in object first, so the adapter is never pulled into them.
target_link_libraries(fw_motion INTERFACE fw_motion_io)
target_compile_options(fw_motion_io PRIVATE -Wall -Wextra -Werror)

if(FW_BUILD_TESTS)
  find_package(cmocka CONFIG REQUIRED)
  foreach(name ik walk keyframe motion motion_cmd)
    add_executable(test_motion_${name} tests/test_${name}.c tests/motion_test_stubs.c)
    target_link_libraries(test_motion_${name} PRIVATE fw_motion ${CMOCKA_LIBRARIES} m)
    target_include_directories(test_motion_${name} PRIVATE ${CMOCKA_INCLUDE_DIR})
    set_target_properties(test_motion_${name} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
    target_compile_options(test_motion_${name} PRIVATE -Wall -Wextra -Werror)
    add_test(NAME motion.${name} COMMAND test_motion_${name})
  endforeach()
endif()
