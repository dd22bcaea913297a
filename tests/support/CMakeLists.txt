# deformd::harness: what the tests and benchmarks share and nothing ships: child processes, DDS
# domain ids and profiles, a deformd under test and its configuration, messages and maps to send,
# shapes and an allocation counter. Headers only, but for the counter (an object library, since
# it replaces operator new in the program that links it).
add_library(deformd_harness INTERFACE)
add_library(deformd::harness ALIAS deformd_harness)
target_include_directories(deformd_harness INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_library(deformd_allocation_counter OBJECT allocation_counter.cc)
target_link_libraries(deformd_allocation_counter PUBLIC deformd::harness)
deformd_target_defaults(deformd_allocation_counter)
