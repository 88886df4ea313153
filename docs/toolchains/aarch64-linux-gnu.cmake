# CMake toolchain file: cross-compile a generated folder for 64-bit ARM Linux (AArch64) with the
# Debian/Ubuntu cross compiler (package gcc-aarch64-linux-gnu).
#   cmake -S <generated folder> -B build-a64 -DCMAKE_TOOLCHAIN_FILE=docs/toolchains/aarch64-linux-gnu.cmake
#   cmake --build build-a64
#   qemu-aarch64 -L /usr/aarch64-linux-gnu build-a64/<robot>_closed_loop    # or run it on the target
# Override the prefix with -DCROSS_PREFIX=... (e.g. aarch64-none-linux-gnu- of the Arm GNU toolchain).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

if(NOT DEFINED CROSS_PREFIX)
  set(CROSS_PREFIX aarch64-linux-gnu-)
endif()
set(CMAKE_C_COMPILER ${CROSS_PREFIX}gcc)
set(CMAKE_CXX_COMPILER ${CROSS_PREFIX}g++)

# Headers and libraries from the target's sysroot only; programs (cmake, python) from the host.
if(NOT DEFINED CMAKE_SYSROOT AND EXISTS /usr/aarch64-linux-gnu)
  set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# try_run and the example under an emulator when the host is not AArch64.
if(NOT CMAKE_HOST_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  find_program(QEMU_AARCH64 qemu-aarch64)
  if(QEMU_AARCH64)
    set(CMAKE_CROSSCOMPILING_EMULATOR ${QEMU_AARCH64} -L /usr/aarch64-linux-gnu)
  endif()
endif()
