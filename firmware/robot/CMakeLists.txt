# The robot layer (robot_*): joint model, servo buses and IMU of the humanoid, on top of the
# Dynamixel bus master and the ADC low-pass filter. Portable C99, no heap, no OS calls.
add_library(fw_robot STATIC robot.c robot_config.c robot_servos.c robot_sensors.c)
target_include_directories(fw_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_robot PUBLIC fw_core fw_drivers fw_control)

if(FW_BUILD_TESTS)
  find_package(cmocka CONFIG REQUIRED)
  add_executable(test_robot tests/test_robot.c)
  target_link_libraries(test_robot PRIVATE fw_robot fw_host ${CMOCKA_LIBRARIES} m)
  target_include_directories(test_robot PRIVATE ${CMOCKA_INCLUDE_DIR})
  add_test(NAME robot.test_robot COMMAND test_robot)
  set_tests_properties(robot.test_robot PROPERTIES TIMEOUT 60)
  # The host platforms' timed bus line the robot layer runs on in the simulator.
  add_executable(test_host_bus tests/test_host_bus.c)
  target_link_libraries(test_host_bus PRIVATE fw_host ${CMOCKA_LIBRARIES})
  target_include_directories(test_host_bus PRIVATE ${CMOCKA_INCLUDE_DIR})
  add_test(NAME robot.test_host_bus COMMAND test_host_bus)
  set_tests_properties(robot.test_host_bus PROPERTIES TIMEOUT 60)
endif()
