# The elastic pipe of paper §5.3 as a 32×3×3 spring lattice: one end face fixed, the other placed
# at (ξ1, ξ2, ξ3) with tangent (cos θ cos φ, cos θ sin φ, sin θ), no twist (Fig. 9).
# SI units: m, Pa, rad. A 1 m polyethylene section, 40 mm × 40 mm; k_lin and k_ang from §5.3.
name: paper-pipe
model: spring_pipe
geometry:
  length: 1.0       # L1 (m)
  width: 0.04       # L2 (m)
  thickness: 0.04   # L3 (m)
material:
  youngs_modulus: 0.8e9   # E (Pa), polyethylene
  poisson_ratio: 0.4      # ν
  yield_strain: 0.025     # e_max on every linear spring; angular springs (1+ν)·e_max (Tresca)
discretisation:
  lattice: [32, 3, 3]     # points along L1, L2, L3 (§5.3)
constraints:
  xi1: [0.5, 1.0]           # m
  xi2: [-0.4, 0.4]          # m
  xi3: [-0.4, 0.4]          # m
  theta: [-1.5707963, 1.5707963]  # rad, elevation of the end tangent
  phi: [-1.5707963, 1.5707963]    # rad, azimuth of the end tangent
