# One configured object in deformd's heartbeat (deformd/msg/ServiceStatus).
string object_id
# Deformations and deformation edges in the object's library.
uint32 library_deformations
uint32 library_edges
# Nodes and edges of the object's roadmap in the current map.
uint32 roadmap_nodes
uint32 roadmap_edges
# Bytes the roadmap and its caches hold (an estimate: nodes, edges, cell index, witnesses,
# search, deformation caches), and the object's bound (max_memory_mb), kept by eviction.
uint64 memory_bytes
uint64 max_memory_bytes
