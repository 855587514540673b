# RHEOBED_SANITIZE=ON (the debug preset) builds everything with AddressSanitizer and
# UndefinedBehaviorSanitizer; any report aborts the test that produced it.
option(RHEOBED_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(RHEOBED_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
