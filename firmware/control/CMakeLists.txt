# Control building blocks: the fixed-point ADC low-pass filter (lpf_*). Portable C99, no heap.
add_library(fw_control STATIC lpf.c)
target_include_directories(fw_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(fw_control PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                                            POSITION_INDEPENDENT_CODE ON)
target_compile_options(fw_control PRIVATE -Wall -Wextra -Werror)

if(FW_BUILD_TESTS)
  find_package(cmocka CONFIG REQUIRED)
  add_executable(test_lpf tests/test_lpf.c)
  target_link_libraries(test_lpf PRIVATE fw_control ${CMOCKA_LIBRARIES} m)
  target_include_directories(test_lpf PRIVATE ${CMOCKA_INCLUDE_DIR})
  set_target_properties(test_lpf PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_compile_options(test_lpf PRIVATE -Wall -Wextra -Werror)
  add_test(NAME control.lpf COMMAND test_lpf)
endif()
