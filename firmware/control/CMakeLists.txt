# Control building blocks: the fixed-point ADC low-pass filter (lpf_*), balance PIDs
# (balance_*) with the lean against a lasting side push (lean_*), gyro drift compensation (attitude_*) and the head reflex (head_reflex_*).
# Portable C99, no heap.
add_library(fw_control STATIC lpf.c balance.c lean.c attitude.c head_reflex.c)
target_include_directories(fw_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_control PUBLIC fw_core)
set_target_properties(fw_control PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(fw_control PRIVATE -Wall -Wextra -Werror)

if(FW_BUILD_TESTS)
  find_package(cmocka CONFIG REQUIRED)
  foreach(name lpf balance lean attitude head_reflex)
    add_executable(test_${name} tests/test_${name}.c)
    target_link_libraries(test_${name} PRIVATE fw_control ${CMOCKA_LIBRARIES} m)
    target_include_directories(test_${name} PRIVATE ${CMOCKA_INCLUDE_DIR})
    set_target_properties(test_${name} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
    target_compile_options(test_${name} PRIVATE -Wall -Wextra -Werror)
    add_test(NAME control.${name} COMMAND test_${name})
  endforeach()
endif()
