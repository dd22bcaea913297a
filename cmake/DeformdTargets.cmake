# Settings every deformd target shares: warnings as errors for our own code, optional sanitizers.

function(deformd_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  if(DEFORMD_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# Libraries get the sanitizer flags on their link interface too, so every executable that links
# them is instrumented at link time.
function(deformd_library target)
  deformd_target_defaults(${target})
  if(DEFORMD_SANITIZE)
    target_link_options(${target} INTERFACE -fsanitize=address,undefined)
  endif()
endfunction()

# deformd_add_test(NAME name SOURCES a.cc ... LIBS lib ... LABELS unit|integration [TIMEOUT s]
#                  [PROFILES udp_loopback shm])
# With PROFILES, the test runs once per Fast DDS profile of deploy/fastdds/ (ctest names
# name_udp_loopback, name_shm), with FASTRTPS_DEFAULT_PROFILES_FILE naming that profile.
function(deformd_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;PROFILES" ${ARGN})
  # The sanitizer build (DEFORMD_UNIT_ONLY) runs only unit tests: don't spend CI time compiling others.
  if(DEFORMD_UNIT_ONLY AND NOT "unit" IN_LIST T_LABELS)
    return()
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  deformd_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEFORMD_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(T_PROFILES)
    foreach(profile IN LISTS T_PROFILES)
      set(file ${PROJECT_SOURCE_DIR}/deploy/fastdds/${profile}.xml)
      if(NOT EXISTS ${file})
        message(FATAL_ERROR "deformd_add_test(${T_NAME}): no Fast DDS profile ${file}")
      endif()
      add_test(NAME ${T_NAME}_${profile} COMMAND ${T_NAME})
      set_tests_properties(${T_NAME}_${profile} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
        ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${file}")
    endforeach()
  else()
    add_test(NAME ${T_NAME} COMMAND ${T_NAME})
    set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()
