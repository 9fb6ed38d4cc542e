# A project of someone else's that uses an installed headtrack: find_package(headtrack) and the
# headtrack::receiver target. tests/install builds it against a tree installed in a temporary prefix.
cmake_minimum_required(VERSION 3.16)
project(headtrack_receiver_example LANGUAGES CXX)
find_package(headtrack 0.1 REQUIRED)
add_executable(receive receive.cpp)
target_link_libraries(receive PRIVATE headtrack::receiver)
