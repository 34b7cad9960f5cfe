# A controller project consuming an installed mrid: configure with
#   cmake -S tests/find_package -B build -DCMAKE_PREFIX_PATH=<mrid install prefix>
cmake_minimum_required(VERSION 3.25)
project(mrid_consumer LANGUAGES CXX C)
set(CMAKE_CXX_STANDARD 20)

find_package(mrid 0.1 REQUIRED COMPONENTS lookup)
add_executable(controller_lookup controller_lookup.cpp)
target_link_libraries(controller_lookup PRIVATE mrid::lookup)

find_package(mrid 0.1 REQUIRED)
add_executable(controller_build controller_build.cpp)
target_link_libraries(controller_build PRIVATE mrid::tables)

# The identified damper from C++ and from strict C99 (a C controller).
add_executable(controller_damper_cpp controller_damper.cpp)
target_link_libraries(controller_damper_cpp PRIVATE mrid::damper)
add_executable(controller_damper_c controller_damper.c)
set_target_properties(controller_damper_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(controller_damper_c PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(controller_damper_c PRIVATE mrid::damper m)
