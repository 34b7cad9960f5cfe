# A controller project consuming an installed mrid: configure with
#   cmake -S tests/find_package -B build -DCMAKE_PREFIX_PATH=<mrid install prefix>
cmake_minimum_required(VERSION 3.25)
project(mrid_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)

find_package(mrid 0.1 REQUIRED COMPONENTS lookup)
add_executable(controller_lookup controller_lookup.cpp)
target_link_libraries(controller_lookup PRIVATE mrid::lookup)

find_package(mrid 0.1 REQUIRED)
add_executable(controller_build controller_build.cpp)
target_link_libraries(controller_build PRIVATE mrid::tables)
