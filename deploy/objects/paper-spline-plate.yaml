# The plate of paper §5.2: both held edges placed in position and tangent (Fig. 7): the second
# edge at (ξ1, ξ3), its tangent turned by θ about x2. SI units: m, Pa, rad.
# The profile is a 4-segment cubic Hermite spline; Eq. 3 by Gauss-Legendre per segment (bending)
# with 2-point reduced integration of the stretching term against membrane locking. Same sheet as
# paper-steel-plate.yaml (0.5 mm, 350 MPa: χ_max = 6.7 /m), see there for why.
#
# Why these ranges (the paper gives none): with χ_max = 6.7 /m the 0.5 m plate, clamped at both
# edges, buckles past its limit once ξ1 < ~0.46 m, and an end offset ξ3 or tangent angle θ adds
# bending of its own (about 6·ξ3/L² and 4·θ/L at the edges). Inside this box a sampled scan found
# every constraint stable and admissible; the paper's wider box ([0.3, 0.5] × ±0.15 × ±1) kept
# about 1 sample in 1000.
name: paper-spline-plate
model: spline_plate
geometry:
  length: 0.5        # L (m)
  width: 0.2         # W (m)
  thickness: 0.0005  # h (m)
material:
  youngs_modulus: 210.0e9     # E (Pa)
  poisson_ratio: 0.3          # ν
  yield_strain: 1.6666667e-3  # σ_y/E; e_max = it, χ_max = 2·e_max/h
discretisation:
  segments: 4        # Hermite segments (control points and vectors at 5 knots)
  gauss_points: 5    # Gauss-Legendre points per segment for the bending term
  samples_along: 33
  samples_across: 5
constraints:
  xi1: [0.465, 0.497]  # ξ1 (m), along x1
  xi3: [-0.04, 0.04]   # ξ3 (m), along x3
  theta: [-0.4, 0.4]   # θ (rad), end tangent about x2
