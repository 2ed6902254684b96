# ski_pin's compiled kernel (src/cpp/), built by `pip install`
# through scikit-build-core. It links the pin wheel's own libpinocchio and
# boost.python, found in the Python environment the build runs in.
#
# Without a C++ compiler, or with SKI_PIN_BUILD_KERNEL=0, nothing is built
# and the package runs on its numpy route (ski_pin.kernel_info() says so).
cmake_minimum_required(VERSION 3.18...3.31)
project(ski_pin_kernel LANGUAGES NONE)

if(DEFINED ENV{SKI_PIN_BUILD_KERNEL} AND "$ENV{SKI_PIN_BUILD_KERNEL}" STREQUAL "0")
  message(WARNING "SKI_PIN_BUILD_KERNEL=0: the compiled kernel is not built")
  return()
endif()
include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(WARNING "ski_pin: no C++ compiler; the compiled kernel is not built "
                  "(install g++ and reinstall to get it)")
  return()
endif()
enable_language(CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import os, cmeel; print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), 'cmeel.prefix'))"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

find_library(PINOCCHIO_LIB pinocchio_default PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
find_library(BOOST_PYTHON_LIB
  NAMES "boost_python${Python_VERSION_MAJOR}${Python_VERSION_MINOR}"
  PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
if(NOT EXISTS "${CMEEL_PREFIX}/include/eigen3/Eigen/Core")
  message(FATAL_ERROR "Eigen headers not found under ${CMEEL_PREFIX}/include/eigen3 (cmeel-eigen)")
endif()

# Six units that share only src/cpp/kernel.hpp (Eigen's core) and
# pin_model.hpp (Pinocchio's multibody types): the chain's state
# (chain.cpp) and dynamics (chain_dynamics.cpp), the compliant split, the
# simulation (constraintDynamics), the bindings, and pin_extract.cpp, the
# only one that parses boost.python. Each unit peaks at about 1.3-1.5 GB in
# the compiler, so two compile at once by default (SKI_PIN_BUILD_JOBS=1
# compiles one at a time: half the memory, about twice the time).
set(SKI_PIN_BUILD_JOBS 2)
if(DEFINED ENV{SKI_PIN_BUILD_JOBS})
  set(SKI_PIN_BUILD_JOBS "$ENV{SKI_PIN_BUILD_JOBS}")
endif()
set_property(GLOBAL APPEND PROPERTY JOB_POOLS ski_pin_compile=${SKI_PIN_BUILD_JOBS})
nanobind_add_module(_kernel NOMINSIZE src/cpp/module.cpp src/cpp/chain.cpp
  src/cpp/chain_dynamics.cpp src/cpp/compliant.cpp src/cpp/sim.cpp src/cpp/pin_extract.cpp)
set_property(TARGET _kernel PROPERTY JOB_POOL_COMPILE ski_pin_compile)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC collects its garbage sooner: about 10 % less peak memory for the
  # same time (measured on chain.cpp: 2.37 -> 2.17 GB).
  target_compile_options(_kernel PRIVATE --param=ggc-min-expand=20 --param=ggc-min-heapsize=131072)
endif()
target_include_directories(_kernel SYSTEM PRIVATE
  "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
# The definitions Pinocchio's own CMake targets set.
target_compile_definitions(_kernel PRIVATE
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12)
target_link_libraries(_kernel PRIVATE "${PINOCCHIO_LIB}" "${BOOST_PYTHON_LIB}")
# site-packages/ski_pin/engine/_kernel*.so -> site-packages/cmeel.prefix/lib
set_target_properties(_kernel PROPERTIES
  INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS _kernel LIBRARY DESTINATION ski_pin/engine)
