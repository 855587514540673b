# Warnings as errors for rheobed's own targets. Call rheobed_warnings(target) on each of them.
function(rheobed_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
    -Wold-style-cast -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
    -Werror
    # Designated initialisers that omit members with defaults are idiomatic here (Options structs).
    -Wno-missing-field-initializers)
  # GCC 12 reports false -Wrestrict/-Wstringop-overflow positives inside libstdc++'s std::string at -O3
  # (GCC bugs 105329, 105651); they are in the standard library, not in our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-stringop-overflow)
  endif()
endfunction()
