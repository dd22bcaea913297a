# service unit tests
