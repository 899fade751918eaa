# Warning and sanitizer flags shared by every swarmloc target.
add_library(swarmloc_warnings INTERFACE)
target_compile_options(swarmloc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough
  $<$<BOOL:${SWARMLOC_WERROR}>:-Werror>)

# Sanitizer builds of everything (tests, apps, plugins). -fno-sanitize-recover=all makes every
# UBSan finding fatal, so a CI run fails on UB instead of printing and passing.
if(SWARMLOC_SANITIZE)
  string(REPLACE ";" "," _san "${SWARMLOC_SANITIZE}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_san})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12's -Wmaybe-uninitialized is unreliable with the sanitizers' instrumentation (its
    # manual says so; it fires inside libstdc++'s std::regex/std::function), so -Werror
    # sanitizer builds would fail on code that the release build proves clean.
    target_compile_options(swarmloc_warnings INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()

# libFuzzer builds (fuzz/, clang only): every library is instrumented for coverage and built
# with ASan+UBSan; only the fuzz targets link the libFuzzer main (-fsanitize=fuzzer).
if(SWARMLOC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWARMLOC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang, or use the 'fuzz' preset")
  endif()
  if(SWARMLOC_SANITIZE)
    message(FATAL_ERROR "SWARMLOC_FUZZ already builds with ASan+UBSan; leave SWARMLOC_SANITIZE empty")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # The tree silences GCC-only warnings by name (#pragma GCC diagnostic ignored
  # "-Wmaybe-uninitialized"); clang must not turn those pragmas into errors.
  target_compile_options(swarmloc_warnings INTERFACE -Wno-unknown-warning-option)
endif()

# swarmloc_target(<name>): apply the project's warnings to a target.
function(swarmloc_target name)
  target_link_libraries(${name} PRIVATE swarmloc_warnings)
endfunction()
