# perception unit tests
deformd_add_test(NAME octomap_decoder_test SOURCES octomap_decoder_test.cc
  LIBS deformd::perception octomap LABELS unit)
# GCC 12's SLP vectorizer (on at -O2) drops the float rounding of point3d's x and y in the
# reference's loop (a centre of -7.96f less 0.04 comes out -8 exactly, not -8.0000000381 as at
# -O1, with -fno-tree-slp-vectorize or with clang), so the reference would disagree with OctoMap.
set_source_files_properties(octomap_decoder_test.cc PROPERTIES
  COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-fno-tree-slp-vectorize>)
deformd_add_test(NAME world_snapshot_test SOURCES world_snapshot_test.cc
  LIBS deformd::perception octomap LABELS unit)
deformd_add_test(NAME collision_checker_test SOURCES collision_checker_test.cc
  LIBS deformd::perception octomap deformd_allocation_counter LABELS unit)
deformd_add_test(NAME scene_test SOURCES scene_test.cc
  LIBS deformd::mesh_file deformd::perception octomap LABELS unit)

# deformctl map-info on the real map and on a file that is not an OctoMap (exit 1, message).
if(TARGET deformctl)
  add_test(NAME deformctl_map_info_geb079
    COMMAND deformctl map-info ${PROJECT_SOURCE_DIR}/data/octomap/geb079.bt --json)
  set_tests_properties(deformctl_map_info_geb079 PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "\"num_occupied_leaves\": 143729")
  add_test(NAME deformctl_map_info_rejects_bad_file
    COMMAND sh -c "out=$(\"$0\" map-info \"$1\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'deformctl: error: .*not an OctoMap file'"
      $<TARGET_FILE:deformctl> ${PROJECT_SOURCE_DIR}/data/octomap/spherical_scan.graph)
  set_tests_properties(deformctl_map_info_rejects_bad_file PROPERTIES LABELS unit)
endif()
deformd_add_test(NAME map_intake_test SOURCES map_intake_test.cc
  LIBS deformd::perception octomap LABELS unit)
