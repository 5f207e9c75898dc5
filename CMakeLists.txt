cmake_minimum_required(VERSION 3.22)
project(otql VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes the C compiler wrapper

# Release by default: research runs are timed, and Debug LibTorch code is ~10x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/third_party/cmake)

include(otql_deps)
include(otql_warnings)

# AddressSanitizer + UndefinedBehaviorSanitizer on everything we compile (scripts/test.sh
# --sanitize builds this in build-asan/): UB stops the test that hits it.
option(OTQL_SANITIZE "build with ASan + UBSan" OFF)
if(OTQL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- core library: config, logging, OT, couplings, networks -------------------------------
# The lower layers (docs/design.md): core/, ot/, nn/, data/. runner/ and cli/ have targets of their own.
file(GLOB OTQL_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/otql/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/otql/ot/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/otql/nn/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/otql/data/*.cpp)
add_library(otql_core STATIC ${OTQL_CORE_SOURCES})
# The source revision for machine lines and reports (otql/core/build_info.h), refreshed at every
# build; the header is rewritten only when it changes, so nothing recompiles otherwise.
set(OTQL_BUILD_INFO_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/otql_build_info.h)
add_custom_target(otql_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${OTQL_BUILD_INFO_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${OTQL_BUILD_INFO_HEADER}
  COMMENT "otql: source revision")
add_dependencies(otql_core otql_build_info)
target_include_directories(otql_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(otql_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(otql_core SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(otql_core PUBLIC ${TORCH_LIBRARIES} ${OTQL_YAML_TARGET} spdlog::spdlog
                      ${HDF5_C_LIBRARIES} Threads::Threads)
# OpenMP: LibTorch's at::parallel_for is header code that only runs in parallel when our TUs
# are compiled with -fopenmp (Debian's LibTorch uses the OpenMP backend). It also lets
# '#pragma omp simd reduction' vectorize the Sinkhorn kernels without -ffast-math.
target_link_libraries(otql_core PUBLIC OpenMP::OpenMP_CXX)
# Where scripts/ lives (helper scripts called by benchmarks and studies).
target_compile_definitions(otql_core PUBLIC OTQL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# One precompiled header for torch, reused by every target (a torch TU: ~24 s -> ~7 s).
target_precompile_headers(otql_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/otql/pch.h)
otql_set_warnings(otql_core)
# Unity batches for the torch TUs (each pays ~9 s just to load the torch PCH here); the
# kernels with their own ISA attributes stay separate.
set_target_properties(otql_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
set_source_files_properties(otql/ot/sinkhorn.cpp otql/nn/fast_forward.cpp otql/nn/fast_backward.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# Their exp/erf loops only vectorize without -ftrapping-math: GCC 12 will not if-convert the
# range clamps in front of a float→int conversion otherwise ("control flow in loop"). Nothing
# here reads floating-point exception flags, and the values computed are the same.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(otql/ot/sinkhorn.cpp otql/nn/fast_forward.cpp otql/nn/fast_backward.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()

# Torch-free sources skip the PCH: loading the 570 MB torch PCH costs ~9 s per TU, more than
# such a file takes to compile (~3 s).
set_source_files_properties(
  otql/core/config.cpp otql/core/config_describe.cpp otql/core/config_docs.cpp otql/core/json.cpp otql/core/files.cpp otql/core/run_dir.cpp otql/data/h5.cpp otql/core/profile.cpp otql/core/process_setup.cpp otql/core/stop_signal.cpp
  otql/ot/sinkhorn_simd.cpp otql/core/build_info.cpp
  otql/cli/main.cpp otql/cli/common.cpp otql/cli/list.cpp otql/cli/collect.cpp envs/env.cpp envs/mujoco_model.cpp envs/registry.cpp
  envs/pointmaze/maze.cpp envs/pointmaze/pointmaze_env.cpp envs/pointmaze/collect.cpp otql/data/dataset.cpp envs/vec_env.cpp
  envs/render/offscreen.cpp envs/render/png.cpp otql/cli/render.cpp envs/manip/robot/mjcf.cpp envs/manip/robot/ik.cpp envs/manip/robot/robot.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)

# ---- tasks (envs/): toy problems now, MuJoCo tasks later --------------------------------------
file(GLOB_RECURSE OTQL_ENV_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/envs/*.cpp)
add_library(otql_envs STATIC ${OTQL_ENV_SOURCES})
target_link_libraries(otql_envs PUBLIC otql_core mujoco::mujoco)
# Offscreen rendering (envs/render/): MuJoCo's renderer finds its GL functions at run time
# through OSMesaGetProcAddress, so OSMesa is linked here; libpng writes the frames.
find_library(OSMESA_LIB OSMesa REQUIRED)
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_package(PNG REQUIRED)
target_include_directories(otql_envs SYSTEM PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(otql_envs PUBLIC ${OSMESA_LIB} PNG::PNG)
target_precompile_headers(otql_envs REUSE_FROM otql_core)
otql_set_warnings(otql_envs)

# ---- agents (agents/): one file pair per algorithm, created by name through the registry ------
file(GLOB OTQL_AGENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/agents/*.cpp)
add_library(otql_agents STATIC ${OTQL_AGENT_SOURCES})
target_link_libraries(otql_agents PUBLIC otql_core)
target_precompile_headers(otql_agents REUSE_FROM otql_core)
# Unity batches: each torch TU costs ~15 s here even with the PCH (clean-build budget).
set_target_properties(otql_agents PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
otql_set_warnings(otql_agents)

# ---- TensorBoard event messages (proto/tensorboard_event.proto), C++ generated at build time -----
# Debian's libprotobuf-dev / protobuf-compiler (scripts/setup.sh); nothing generated is checked in.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OTQL_PROTOBUF REQUIRED protobuf)
find_program(OTQL_PROTOC protoc REQUIRED)
set(OTQL_TB_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/proto/tensorboard_event.proto)
set(OTQL_TB_OUT ${CMAKE_BINARY_DIR}/proto_gen_tb)
add_custom_command(
  OUTPUT ${OTQL_TB_OUT}/tensorboard_event.pb.cc ${OTQL_TB_OUT}/tensorboard_event.pb.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${OTQL_TB_OUT}
  COMMAND ${OTQL_PROTOC} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto --cpp_out=${OTQL_TB_OUT} ${OTQL_TB_PROTO}
  DEPENDS ${OTQL_TB_PROTO}
  COMMENT "protoc: C++ messages of proto/tensorboard_event.proto")
add_library(otql_tbproto STATIC ${OTQL_TB_OUT}/tensorboard_event.pb.cc)
set_target_properties(otql_tbproto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(otql_tbproto SYSTEM PUBLIC ${OTQL_TB_OUT} ${OTQL_PROTOBUF_INCLUDE_DIRS})
target_link_libraries(otql_tbproto PUBLIC ${OTQL_PROTOBUF_LINK_LIBRARIES})

# ---- runner (otql/runner/): ties tasks, data, buffer and agents together -------------------------
file(GLOB OTQL_RUNNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/otql/runner/*.cpp)
add_library(otql_runner STATIC ${OTQL_RUNNER_SOURCES})
target_link_libraries(otql_runner PUBLIC otql_envs otql_agents otql_tbproto)
# Its protobuf include stays out of the unity batches' PCH-sharing sources (tensorboard.cpp alone).
set_source_files_properties(otql/runner/tensorboard.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
target_precompile_headers(otql_runner REUSE_FROM otql_core)
set_target_properties(otql_runner PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
otql_set_warnings(otql_runner)

# ---- serve (otql/serve/): the gRPC policy server; C++ stubs generated from proto/ at build time ---
# Debian's libgrpc++-dev / protobuf-compiler-grpc (scripts/setup.sh); nothing generated is checked in.
pkg_check_modules(OTQL_GRPC REQUIRED grpc++ protobuf)
find_program(OTQL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
set(OTQL_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/proto/otql_policy.proto)
set(OTQL_PROTO_OUT ${CMAKE_BINARY_DIR}/proto_gen)
set(OTQL_PROTO_SRCS ${OTQL_PROTO_OUT}/otql_policy.pb.cc ${OTQL_PROTO_OUT}/otql_policy.grpc.pb.cc)
add_custom_command(
  OUTPUT ${OTQL_PROTO_SRCS} ${OTQL_PROTO_OUT}/otql_policy.pb.h ${OTQL_PROTO_OUT}/otql_policy.grpc.pb.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${OTQL_PROTO_OUT}
  COMMAND ${OTQL_PROTOC} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto --cpp_out=${OTQL_PROTO_OUT} --grpc_out=${OTQL_PROTO_OUT}
          --plugin=protoc-gen-grpc=${OTQL_GRPC_CPP_PLUGIN} ${OTQL_PROTO}
  DEPENDS ${OTQL_PROTO}
  COMMENT "protoc: C++ stubs of proto/otql_policy.proto")
add_library(otql_proto STATIC ${OTQL_PROTO_SRCS})
target_include_directories(otql_proto SYSTEM PUBLIC ${OTQL_PROTO_OUT})
# Include folders and libraries only: pkg-config's -DNOMINMAX (a Windows macro) would make every
# TU that links this compile without the torch PCH (a PCH needs the same macros).
target_include_directories(otql_proto SYSTEM PUBLIC ${OTQL_GRPC_INCLUDE_DIRS})
target_link_libraries(otql_proto PUBLIC ${OTQL_GRPC_LINK_LIBRARIES})
file(GLOB OTQL_SERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/otql/serve/*.cpp)
add_library(otql_serve STATIC ${OTQL_SERVE_SOURCES})
target_link_libraries(otql_serve PUBLIC otql_runner otql_proto)
target_precompile_headers(otql_serve REUSE_FROM otql_core)
set_target_properties(otql_serve PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
# The Python client's stubs (clients/python/otql_client), from the same .proto, when the plugin is there.
find_program(OTQL_GRPC_PY_PLUGIN grpc_python_plugin)
if(OTQL_GRPC_PY_PLUGIN)
  set(OTQL_PY_STUBS ${CMAKE_BINARY_DIR}/clients/python)
  add_custom_command(
    OUTPUT ${OTQL_PY_STUBS}/otql_policy_pb2.py ${OTQL_PY_STUBS}/otql_policy_pb2_grpc.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${OTQL_PY_STUBS}
    COMMAND ${OTQL_PROTOC} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto --python_out=${OTQL_PY_STUBS} --grpc_out=${OTQL_PY_STUBS}
            --plugin=protoc-gen-grpc=${OTQL_GRPC_PY_PLUGIN} ${OTQL_PROTO}
    DEPENDS ${OTQL_PROTO}
    COMMENT "protoc: Python stubs of proto/otql_policy.proto")
  add_custom_target(otql_py_stubs ALL DEPENDS ${OTQL_PY_STUBS}/otql_policy_pb2.py)
endif()
# The request checks are torch-free (the fuzz test's subject).
set_source_files_properties(otql/serve/decode.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
otql_set_warnings(otql_serve)

# ---- the CLI: build/otql ----------------------------------------------------------------------
file(GLOB OTQL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/otql/cli/*.cpp)
add_executable(otql_cli ${OTQL_CLI_SOURCES})
set_target_properties(otql_cli PROPERTIES OUTPUT_NAME otql RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(otql_cli PRIVATE otql_serve CLI11::CLI11)
target_precompile_headers(otql_cli REUSE_FROM otql_core)
set_target_properties(otql_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
otql_set_warnings(otql_cli)

# ---- tests (Catch2 v2 through ctest) ----------------------------------------------------------
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
