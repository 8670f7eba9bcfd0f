# CMake toolchain file for the Cortex-M3 cross build (Debian's gcc-arm-none-eabi + newlib).
#
#   cmake -S firmware -B build/cortex_m -DFW_PLATFORM=cortex_m \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/platform/cortex_m/arm-none-eabi.cmake
#
# Soft-float on purpose: the Cortex-M3 has no FPU, so doubles and floats go through libgcc, as
# on the thesis's SuperH chips. Try-compiles build a static library because a bare-metal
# executable cannot link without our startup code and linker script.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy for the cross build")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size for the cross build")
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(FW_CPU_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft")
set(CMAKE_C_FLAGS_INIT "${FW_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "${FW_CPU_FLAGS}")
# nano.specs: newlib-nano's small vsnprintf for the log; the heap stays disabled (cm_syscalls.c).
set(CMAKE_EXE_LINKER_FLAGS_INIT "${FW_CPU_FLAGS} --specs=nano.specs -nostartfiles")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
