# The Python module mrid's compiled part, mrid/_mrid (pybind11 from Debian's
# python3-pybind11). Built by the repository's setup.py (pip install .),
# which configures with -DMRID_BUILD_PYTHON=ON; the stage libraries are
# position-independent for it (src/CMakeLists.txt).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND ${Python3_EXECUTABLE} -m pybind11 --cmakedir
                OUTPUT_VARIABLE mrid_pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE mrid_pybind11_status)
if(NOT mrid_pybind11_status EQUAL 0)
  message(FATAL_ERROR "${Python3_EXECUTABLE} has no pybind11 (Debian: apt-get install python3-pybind11)")
endif()
find_package(pybind11 2.6 REQUIRED CONFIG HINTS ${mrid_pybind11_dir})

pybind11_add_module(_mrid MODULE src/module.cpp)
# What the bound entry points need (not report, batch, synthetic: less to compile).
target_link_libraries(_mrid PRIVATE mrid_tables mrid_damper CLI11::CLI11)
target_compile_definitions(_mrid PRIVATE MRID_VERSION="${PROJECT_VERSION}")
target_compile_options(_mrid PRIVATE -Wall -Wextra)
if(MRID_PYTHON_OUTPUT_DIR)  # where setup.py collects it
  set_target_properties(_mrid PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MRID_PYTHON_OUTPUT_DIR})
endif()
