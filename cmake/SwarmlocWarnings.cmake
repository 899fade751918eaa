# Warning and sanitizer flags shared by every swarmloc target.
add_library(swarmloc_warnings INTERFACE)
target_compile_options(swarmloc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough
  $<$<BOOL:${SWARMLOC_WERROR}>:-Werror>)

if(SWARMLOC_SANITIZE)
  string(REPLACE ";" "," _san "${SWARMLOC_SANITIZE}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_san})
endif()

# swarmloc_target(<name>): apply the project's warnings to a target.
function(swarmloc_target name)
  target_link_libraries(${name} PRIVATE swarmloc_warnings)
endfunction()
