# The steel plate of paper §5.1: bent by pushing its two held edges to a distance d (Fig. 5, 6).
# SI units: m, Pa, rad. The profile is a 10-point Bézier curve, Eq. 3 integrated by Simpson's rule.
#
# Why 0.5 mm and 350 MPa: the elastic limit of a sheet in bending is χ_max = 2·e_max/h. A 1 mm
# mild-steel sheet (250 MPa) would allow χ_max = 2.4 /m, a radius of 0.42 m: the 0.5 m plate could
# barely arch at all, and the U-shaped hole of Fig. 6 would be out of reach. A 0.5 mm cold-rolled
# sheet (σ_y = 350 MPa, e_max = 1.67e-3) allows χ_max = 6.7 /m (radius 0.15 m): the pinned plate
# stays admissible down to d ≈ 0.74 L, arching about 0.15 m, enough to thread a hole.
name: paper-steel-plate
model: bezier_plate
geometry:
  length: 0.5        # L (m), the profile along x1
  width: 0.2         # W (m), along x2, the held edges
  thickness: 0.0005  # h (m)
material:
  youngs_modulus: 210.0e9     # E (Pa)
  poisson_ratio: 0.3          # ν
  yield_strain: 1.6666667e-3  # σ_y/E = 350 MPa / 210 GPa; e_max = it, χ_max = 2·e_max/h
discretisation:
  control_points: 10   # Bézier control points (§5.1)
  simpson_points: 41   # Simpson samples of Eq. 3 (odd)
  samples_along: 33    # shape samples along x1
  samples_across: 5    # and across x2
constraints:
  d: [0.35, 0.5]       # distance between the held edges (m), d ≤ L
