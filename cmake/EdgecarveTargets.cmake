# Target helpers: every project target gets the same warnings, sanitizer
# flags and optional clang-tidy, so no flag is ever set globally.

function(edgecarve_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor
                                           -Wcast-align -Wunused)
  # -Wshadow=local is GCC-only; clang's -Wshadow is broader than the team's
  # rule, so clang builds (fuzzing) rely on the GCC build to enforce it.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wshadow=local)
  endif()
  if(EDGECARVE_WERROR_ENABLED)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s string
  # concatenation at -O2/-O3 (GCC bug 105329).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(EDGECARVE_ASAN_ENABLED)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
    # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++'s <regex>
    # under the sanitizers (the GCC manual warns that sanitizers raise this
    # warning's false-positive rate); -Werror would stop the ASan build.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
    endif()
  endif()
  if(EDGECARVE_TSAN_ENABLED)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PUBLIC -fsanitize=thread)
  endif()
  # Coverage feedback for libFuzzer in every project library; only the fuzz
  # executables link the libFuzzer driver itself (tests/fuzz/CMakeLists.txt).
  if(EDGECARVE_FUZZ_ENABLED)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                             -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
  # Two libraries defining the same-named type differently (e.g. a struct of
  # the same name in one namespace) are undefined behaviour that the compiler
  # cannot see one file at a time; GCC's link-time optimiser compares the
  # types of all objects and reports them under -Wodr. Only that warning is
  # made fatal: LTO's other link-time warnings stay warnings.
  if(EDGECARVE_ODR_CHECK)
    target_compile_options(${target} PRIVATE -flto=auto -Wodr -Werror=odr)
    target_link_options(${target} PRIVATE -flto=auto -Wodr -Werror=odr)
  endif()
  if(EDGECARVE_CLANG_TIDY_ENABLED)
    set_target_properties(${target} PROPERTIES CXX_CLANG_TIDY "clang-tidy")
  endif()
endfunction()

# edgecarve_add_library(NAME <name> SRCS ... [PUBLIC_LINK ...] [PRIVATE_LINK ...])
# Headers live beside their sources and are included from the repository
# root, e.g. #include "core/common/time.h".
function(edgecarve_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(${ARG_NAME} PUBLIC "${PROJECT_SOURCE_DIR}")
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE ${ARG_PRIVATE_LINK})
  set_target_properties(${ARG_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  edgecarve_target_defaults(${ARG_NAME})
endfunction()

# edgecarve_add_executable(NAME <name> SRCS ... [LINK ...] [INSTALL])
function(edgecarve_add_executable)
  cmake_parse_arguments(ARG "INSTALL" "NAME" "SRCS;LINK" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LINK})
  # Every program lands in <build>/bin, where scripts and tests find it.
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
  edgecarve_target_defaults(${ARG_NAME})
  if(ARG_INSTALL)
    install(TARGETS ${ARG_NAME} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()

# edgecarve_add_test(NAME <module/name> SRCS ... [LINK ...] [LABELS ...] [TIMEOUT s])
# One executable per test file group, registered with ctest under the
# module-qualified name; the shared test main resets seeds before each test.
function(edgecarve_add_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SRCS;LINK;LABELS" ${ARGN})
  string(REPLACE "/" "_" exe "test_${ARG_NAME}")
  add_executable(${exe} ${ARG_SRCS})
  target_link_libraries(${exe} PRIVATE edgecarve_test_support ${ARG_LINK})
  edgecarve_target_defaults(${exe})
  add_test(NAME ${ARG_NAME} COMMAND ${exe})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(environment "EDGECARVE_BINARY_DIR=${PROJECT_BINARY_DIR}")
  if(EDGECARVE_TSAN_ENABLED)
    # Suppressions for code outside the project; the daemons a test starts
    # inherit them. A report fails the test (exit code 66).
    list(APPEND environment
      "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/reliability/tsan-suppressions.txt")
  endif()
  set_tests_properties(${ARG_NAME} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}"
    ENVIRONMENT "${environment}")
endfunction()
