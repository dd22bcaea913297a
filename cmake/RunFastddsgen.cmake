# Runs fastddsgen for one .idl in a scratch folder and copies the four files deformd keeps, as
# `cmake -P` from idl/CMakeLists.txt. fastddsgen (a Java program) now and then exits without
# writing every file when the machine is loaded, so a run that leaves one out is retried, and a
# run that keeps failing stops the build with fastddsgen's own output.
# Variables: FASTDDSGEN, IDL_ROOT, IDL, NAME, SCRATCH, OUT.
set(kept ${NAME}.h ${NAME}.cxx ${NAME}PubSubTypes.h ${NAME}PubSubTypes.cxx)
foreach(attempt 1 2 3)
  file(REMOVE_RECURSE ${SCRATCH})
  file(MAKE_DIRECTORY ${SCRATCH} ${OUT})
  execute_process(
    COMMAND ${FASTDDSGEN} -typeros2 -replace -d ${SCRATCH} -I ${IDL_ROOT} ${IDL}
    RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE log)
  set(missing)
  foreach(f IN LISTS kept)
    if(NOT EXISTS ${SCRATCH}/${f})
      list(APPEND missing ${f})
    endif()
  endforeach()
  if(rc EQUAL 0 AND NOT missing)
    foreach(f IN LISTS kept)
      file(COPY_FILE ${SCRATCH}/${f} ${OUT}/${f})
    endforeach()
    file(REMOVE_RECURSE ${SCRATCH})
    return()
  endif()
  message(STATUS "fastddsgen ${IDL}: attempt ${attempt} failed (exit ${rc}; missing: ${missing})")
endforeach()
message(FATAL_ERROR "fastddsgen could not generate ${IDL} in three attempts; its output:\n${log}")
