# Builds lagbang._flow (src/flow.cpp), the compiled arc integrator of lagbang.Robot, and
# lagbang._equations (src/equations.cpp), the thesis's closed-form systems on the same
# integrator (src/arc_integrator.hpp).
# Driven by scikit-build-core from pyproject.toml; everything it needs is a build
# requirement there: pybind11, and the headers of Pinocchio (libpinocchio), Eigen
# (cmeel-eigen) and Boost (cmeel-boost), used header-only (no Pinocchio library is linked).
cmake_minimum_required(VERSION 3.18)
project(lagbang_flow LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)  # -O3 -DNDEBUG
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# The cmeel wheels install their headers under <site-packages>/cmeel.prefix/include.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import importlib.metadata as m; print(';'.join(str(m.distribution(d).locate_file('cmeel.prefix/' + s)) for d, s in (('libpinocchio', 'include'), ('cmeel-eigen', 'include/eigen3'), ('cmeel-boost', 'include'))))"
  OUTPUT_VARIABLE LAGBANG_HEADER_DIRS
  OUTPUT_STRIP_TRAILING_WHITESPACE
  COMMAND_ERROR_IS_FATAL ANY)
foreach(dir IN LISTS LAGBANG_HEADER_DIRS)
  if(NOT IS_DIRECTORY "${dir}")
    message(FATAL_ERROR "header folder ${dir} is missing: install the build requirements "
                        "of pyproject.toml (libpinocchio, cmeel-eigen, cmeel-boost)")
  endif()
endforeach()
message(STATUS "lagbang._flow headers: ${LAGBANG_HEADER_DIRS}")

pybind11_add_module(_flow MODULE src/flow.cpp)
target_include_directories(_flow SYSTEM PRIVATE ${LAGBANG_HEADER_DIRS})
# The definitions Pinocchio's CMake target pinocchio::pinocchio_headers exports.
target_compile_definitions(_flow PRIVATE
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12)

# No Pinocchio here: Eigen and pybind11 only, so it compiles in seconds.
pybind11_add_module(_equations MODULE src/equations.cpp)
target_include_directories(_equations SYSTEM PRIVATE ${LAGBANG_HEADER_DIRS})
install(TARGETS _flow _equations LIBRARY DESTINATION lagbang)
