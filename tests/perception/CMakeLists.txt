# perception unit tests
deformd_add_test(NAME octomap_decoder_test SOURCES octomap_decoder_test.cc
  LIBS deformd::perception octomap LABELS unit)
