# An outside project that uses an installed voxfuse: find_package + linked targets, nothing else.
cmake_minimum_required(VERSION 3.16)
project(voxfuse_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(voxfuse REQUIRED)
add_executable(voxfuse_consumer main.cpp)
target_link_libraries(voxfuse_consumer PRIVATE voxfuse::fusion)
