# The elastic pipe of paper §5.3 as a 32×3×3 spring lattice: one end face fixed, the other placed
# at (ξ1, ξ2, ξ3) with tangent (cos θ cos φ, cos θ sin φ, sin θ), no twist (Fig. 9).
# SI units: m, Pa, rad. A 1 m polyethylene pipe, 10 mm × 10 mm; k_lin and k_ang from §5.3.
#
# The paper gives no section or ranges. Why 10 mm: every linear spring's strain is the fibre strain
# (stretch plus h/2 times curvature), and it must stay below e_max = 0.025. A 40 mm section bends
# no tighter than a 0.8 m radius and, being stiff against buckling, takes any end pushed towards
# the other end as axial strain: no sample of a wide 5-D box stays within its limits. At 10 mm the
# pipe buckles instead (bend radius down to 0.2 m). Why these ranges: the end must stay about one
# pipe length from the origin (the pipe hardly stretches, and buckling it by more than ~9 % of its
# length bends it past the limit), so ξ1 is kept near L for the lateral offsets and end angles
# below; a sampled scan of this box kept ~97 % of the constraints as stable and admissible.
name: paper-pipe
model: spring_pipe
geometry:
  length: 1.0       # L1 (m)
  width: 0.01       # L2 (m)
  thickness: 0.01   # L3 (m)
material:
  youngs_modulus: 0.8e9   # E (Pa), polyethylene
  poisson_ratio: 0.4      # ν
  yield_strain: 0.025     # e_max on every linear spring; angular springs (1+ν)·e_max (Tresca)
discretisation:
  lattice: [32, 3, 3]     # points along L1, L2, L3 (§5.3)
constraints:
  xi1: [0.91, 0.985]        # m
  xi2: [-0.12, 0.12]        # m
  xi3: [-0.12, 0.12]        # m
  theta: [-0.35, 0.35]      # rad, elevation of the end tangent
  phi: [-0.35, 0.35]        # rad, azimuth of the end tangent
