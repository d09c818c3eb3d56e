# smokevis — one build. Modules depend downwards only: server/client -> study -> cache -> core.
cmake_minimum_required(VERSION 3.25)
project(smokevis VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# --- instruction set --------------------------------------------------------------------------
# Next to Embree (which picks its own ISA at run time) the path tracer's cost is its 41-band
# spectral loops; AVX2/FMA make them ~2x wider. `auto`: x86-64-v3 (AVX2, FMA, BMI2; x86 CPUs since
# 2013/2015) when the build machine runs it, the x86-64 baseline otherwise. setup.sh builds on the
# machine that runs the binaries; for binaries that must run on any x86-64, configure with
# -DSMOKEVIS_ARCH=x86-64 (docs/operations.md).
set(SMOKEVIS_ARCH "auto" CACHE STRING "-march for smokevis: auto, or an -march value (x86-64, x86-64-v3, native), or none")
set(_smokevis_march "")
if(SMOKEVIS_ARCH STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    file(WRITE ${CMAKE_BINARY_DIR}/cpu_level_check.cpp
         "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"x86-64-v3\") ? 0 : 1; }\n")
    try_run(_cpu_v3_run _cpu_v3_compile ${CMAKE_BINARY_DIR}/cpu_level_check ${CMAKE_BINARY_DIR}/cpu_level_check.cpp)
    if(_cpu_v3_compile AND _cpu_v3_run EQUAL 0)
      set(_smokevis_march "x86-64-v3")
    endif()
  endif()
elseif(NOT SMOKEVIS_ARCH STREQUAL "none")
  set(_smokevis_march "${SMOKEVIS_ARCH}")
endif()
if(_smokevis_march)
  # No contraction of a*b+c into FMAs: the numbers stay those of the baseline build (the same
  # images whatever the instruction set), and code written to agree bit for bit with a reference
  # form (the ARIC zone's cheap rejects) keeps agreeing.
  add_compile_options(-march=${_smokevis_march} -ffp-contract=off)
endif()
message(STATUS "smokevis: -march=${_smokevis_march} (SMOKEVIS_ARCH=${SMOKEVIS_ARCH})")

# --- dependencies (Debian 12 packages; see setup.sh) ----------------------------------------
find_package(TBB CONFIG REQUIRED)            # before OpenVDB, or CMake sees duplicate TBB targets
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)             # the client's command line (libcli11-dev)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)               # SHA-256 of streamed files and snapshots (libssl-dev)
find_package(GTest REQUIRED)
find_package(benchmark CONFIG QUIET)
find_package(Threads REQUIRED)

# Where the shared reference data lives (CIE tables are compiled in; tests read FDS/Cornell data).
set(SMOKEVIS_DATA_DIR ${CMAKE_SOURCE_DIR}/data CACHE PATH "bundled reference data")

# --- libraries --------------------------------------------------------------------------------
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/core/*.cpp)
add_library(smokevis_core STATIC ${CORE_SOURCES})
target_include_directories(smokevis_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(smokevis_core PUBLIC embree OpenVDB::openvdb TBB::tbb OpenEXR::OpenEXR PNG::PNG
  spdlog::spdlog nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader OpenSSL::Crypto Threads::Threads)
target_compile_definitions(smokevis_core PUBLIC SMOKEVIS_DATA_DIR="${SMOKEVIS_DATA_DIR}"
  SMOKEVIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Spectral exp (core/spectrum.cpp) is branch-free selects on float compares; GCC if-converts and
# vectorises them only without trapping math (smokevis never enables floating-point exceptions).
set_source_files_properties(${CMAKE_SOURCE_DIR}/core/spectrum.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

file(GLOB CACHE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cache/*.cpp)
if(CACHE_SOURCES)
  add_library(smokevis_cache STATIC ${CACHE_SOURCES})
else()
  add_library(smokevis_cache INTERFACE)
endif()
if(CACHE_SOURCES)
  target_link_libraries(smokevis_cache PUBLIC smokevis_core)
else()
  target_link_libraries(smokevis_cache INTERFACE smokevis_core)
endif()

file(GLOB STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/study/*.cpp)
if(STUDY_SOURCES)
  add_library(smokevis_study STATIC ${STUDY_SOURCES})
  target_link_libraries(smokevis_study PUBLIC smokevis_cache)
else()
  add_library(smokevis_study INTERFACE)
  target_link_libraries(smokevis_study INTERFACE smokevis_cache)
endif()

# --- public API (protobuf + gRPC) ---------------------------------------------------------------
file(GLOB PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/proto/smokevis/v1/*.proto)
if(PROTO_FILES)
  set(PROTO_OUT ${CMAKE_BINARY_DIR}/proto_gen)
  file(MAKE_DIRECTORY ${PROTO_OUT})
  get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
  # One protoc run for all files: the generated sources include each other's headers, so they must
  # all exist before any of them compiles.
  set(PROTO_SRCS)
  set(PROTO_OUTPUTS)
  foreach(p ${PROTO_FILES})
    get_filename_component(n ${p} NAME_WE)
    set(o ${PROTO_OUT}/smokevis/v1/${n})
    list(APPEND PROTO_SRCS ${o}.pb.cc ${o}.grpc.pb.cc)
    list(APPEND PROTO_OUTPUTS ${o}.pb.cc ${o}.pb.h ${o}.grpc.pb.cc ${o}.grpc.pb.h)
  endforeach()
  add_custom_command(
    OUTPUT ${PROTO_OUTPUTS}
    COMMAND protobuf::protoc --proto_path=${CMAKE_SOURCE_DIR}/proto --cpp_out=${PROTO_OUT}
            --grpc_out=${PROTO_OUT} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${PROTO_FILES}
    DEPENDS ${PROTO_FILES} VERBATIM)
  add_library(smokevis_proto STATIC ${PROTO_SRCS})
  target_include_directories(smokevis_proto PUBLIC ${PROTO_OUT})
  target_link_libraries(smokevis_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
  target_compile_options(smokevis_proto PRIVATE -w)
endif()

# --- programs -----------------------------------------------------------------------------------
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/server/*.cpp)
list(REMOVE_ITEM SERVER_SOURCES ${CMAKE_SOURCE_DIR}/server/main.cpp)
if(SERVER_SOURCES AND TARGET smokevis_proto)
  # Everything but main() in a library, so tests/server links the journal, registry, ... directly.
  add_library(smokevisd_lib STATIC ${SERVER_SOURCES})
  target_link_libraries(smokevisd_lib PUBLIC smokevis_study smokevis_proto SQLite::SQLite3)
  find_library(GRPCPP_REFLECTION grpc++_reflection)
  if(GRPCPP_REFLECTION)
    target_link_libraries(smokevisd_lib PUBLIC ${GRPCPP_REFLECTION})
    target_compile_definitions(smokevisd_lib PUBLIC SMOKEVIS_HAVE_GRPC_REFLECTION=1)
  endif()
  add_executable(smokevisd ${CMAKE_SOURCE_DIR}/server/main.cpp)
  target_link_libraries(smokevisd PRIVATE smokevisd_lib)
endif()

file(GLOB CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/client/*.cpp)
if(CLIENT_SOURCES)
  add_executable(smokevis ${CLIENT_SOURCES})
  target_link_libraries(smokevis PRIVATE smokevis_study CLI11::CLI11)
  if(TARGET smokevis_proto)
    target_link_libraries(smokevis PRIVATE smokevis_proto)
  endif()
endif()

file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
foreach(t ${TOOL_SOURCES})
  get_filename_component(n ${t} NAME_WE)
  add_executable(${n} ${t})
  target_link_libraries(${n} PRIVATE smokevis_study)
endforeach()

# --- tests: one executable per tests/<module>/, labelled by module -------------------------------
enable_testing()
include(GoogleTest)
set(TEST_LINK_core smokevis_core)
set(TEST_LINK_cache smokevis_cache)
set(TEST_LINK_study smokevis_study)
set(TEST_LINK_validation smokevis_study)
set(TEST_LINK_server smokevis_study)
set(TEST_LINK_client smokevis_study)
set(TEST_LINK_integration smokevis_study)
set(TEST_LABEL_core unit)
set(TEST_LABEL_cache unit)
set(TEST_LABEL_study unit)
set(TEST_LABEL_server unit)
set(TEST_LABEL_client unit)
set(TEST_LABEL_validation validation)
set(TEST_LABEL_integration integration)
foreach(m core cache study validation server client integration)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${m}/*_test.cpp)
  if(srcs)
    add_executable(${m}_tests ${srcs})
    target_link_libraries(${m}_tests PRIVATE ${TEST_LINK_${m}} GTest::gtest GTest::gtest_main)
    if(TARGET smokevis_proto AND (m STREQUAL "server" OR m STREQUAL "integration"))
      target_link_libraries(${m}_tests PRIVATE smokevis_proto)
    endif()
    if(TARGET smokevisd_lib AND m STREQUAL "server")
      target_link_libraries(${m}_tests PRIVATE smokevisd_lib)
    endif()
    target_compile_definitions(${m}_tests PRIVATE SMOKEVIS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
    # These tests run the real binaries: building the tests alone must not run stale ones.
    if((m STREQUAL "client" OR m STREQUAL "core") AND TARGET smokevis)
      add_dependencies(${m}_tests smokevis)
    endif()
    if(m STREQUAL "integration" AND TARGET smokevis AND TARGET smokevisd)
      add_dependencies(${m}_tests smokevis smokevisd)
    endif()
    gtest_discover_tests(${m}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${TEST_LABEL_${m}} TIMEOUT 900)
  endif()
endforeach()

# --- benchmarks ---------------------------------------------------------------------------------
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
foreach(b ${BENCH_SOURCES})
  get_filename_component(n ${b} NAME_WE)
  add_executable(${n} ${b})
  target_link_libraries(${n} PRIVATE smokevis_study)
  if(TARGET benchmark::benchmark)
    target_link_libraries(${n} PRIVATE benchmark::benchmark)
  endif()
endforeach()
