# integration tests: separate processes over DDS, each on its own domain id
