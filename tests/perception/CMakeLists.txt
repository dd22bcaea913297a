# perception unit tests
