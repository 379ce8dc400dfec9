# Cross-compiling for 64-bit ARM Linux with Debian's g++-aarch64-linux-gnu and the arm64 builds of
# the libraries (dpkg multiarch: /usr/lib/aarch64-linux-gnu); the programs run under qemu-user.
# Used by scripts/test-aarch64.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# Headers are shared by every architecture (/usr/include); libraries and their CMake packages
# are the arm64 ones only: the host's must never be found.
set(CMAKE_IGNORE_PREFIX_PATH /usr/lib/x86_64-linux-gnu)
set(CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/cmake)
# Run against the multiarch arm64 C library and loader (libc6:arm64, libgomp1:arm64), not the
# cross packages' copies under /usr/aarch64-linux-gnu: their loader with the multiarch libc.so
# (another Debian revision of 2.36) hung in pthread_create.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /)
