# dns/analysis: coarse graining, double averaging and stress balances of run-dns outputs -> Profiles
# (DESIGN.md §2, §5 "Analysis"). Its own target: it reads the snapshot schema (base) and writes Profiles
# (rheology), and does not link the engine.
add_library(rheobed_dns_analysis src/depth_kernel.cpp src/depth_profiles.cpp)
add_library(rheobed::dns_analysis ALIAS rheobed_dns_analysis)
target_include_directories(rheobed_dns_analysis PUBLIC include)
target_link_libraries(rheobed_dns_analysis PUBLIC rheobed::base rheobed::rheology)
rheobed_warnings(rheobed_dns_analysis)

add_executable(dns-profiles app/dns_profiles.cpp)
target_link_libraries(dns-profiles PRIVATE rheobed::dns_analysis CLI11::CLI11)
target_compile_definitions(dns-profiles PRIVATE RHEOBED_SCRIPT_DIR="${CMAKE_SOURCE_DIR}/scripts")
rheobed_warnings(dns-profiles)
