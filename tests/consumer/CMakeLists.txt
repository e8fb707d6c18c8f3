# A program built against an installed bdem, as a user project would be (tests/test_install.sh):
#   cmake -S tests/consumer -B BUILD -DCMAKE_PREFIX_PATH=PREFIX && cmake --build BUILD
cmake_minimum_required(VERSION 3.25)
project(bdem_consumer LANGUAGES CXX)
find_package(bdem 0.1 REQUIRED)
add_executable(bdem_consumer main.cpp)
target_link_libraries(bdem_consumer PRIVATE bdem::core)
