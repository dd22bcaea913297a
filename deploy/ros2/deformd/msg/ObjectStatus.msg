# One configured object in deformd's heartbeat (deformd/msg/ServiceStatus).
string object_id
# Deformations and deformation edges in the object's library.
uint32 library_deformations
uint32 library_edges
# Nodes and edges of the object's roadmap in the current map.
uint32 roadmap_nodes
uint32 roadmap_edges
