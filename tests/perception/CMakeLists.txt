# perception unit tests
deformd_add_test(NAME octomap_decoder_test SOURCES octomap_decoder_test.cc
  LIBS deformd::perception octomap LABELS unit)
deformd_add_test(NAME world_snapshot_test SOURCES world_snapshot_test.cc
  LIBS deformd::perception octomap LABELS unit)
deformd_add_test(NAME collision_checker_test SOURCES collision_checker_test.cc allocation_counter.cc
  LIBS deformd::perception octomap LABELS unit)
deformd_add_test(NAME scene_test SOURCES scene_test.cc
  LIBS deformd::perception octomap LABELS unit)
