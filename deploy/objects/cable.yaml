# A 1 m cable, 10 mm across, as a 50-edge discrete elastic rod (stretch, shear, bend, twist), both
# ends clamped; m is the second end's position and rotation vector relative to the first.
# SI units: m, Pa, rad.
name: cable
model: elastic_rod
geometry:
  length: 1.0      # m
  radius: 0.005    # m, circular cross-section
material:
  youngs_modulus: 1.0e9   # E (Pa), effective: copper core in a polymer jacket
  poisson_ratio: 0.35     # ν; G = E/(2(1+ν))
  max_stretch: 0.02       # e_max on every edge
  max_curvature: 10.0     # χ_max (1/m): minimum bend radius 0.1 m = 10 diameters
discretisation:
  segments: 50        # rod edges
  samples_across: 6   # shape samples around each node
constraints:
  xi1: [-0.2, 1.0]    # m
  xi2: [-0.6, 0.6]    # m
  xi3: [-0.6, 0.6]    # m
  # rad, rotation vector of the second end. Each at most 1.8 (π/√3), so |r| < π in the whole
  # box: every end orientation has one rotation vector, and the straight constraint line between
  # two near deformations turns the end the short way. With ±π, |r| reached 5.4 rad: an end
  # turned by 2π - |r| the other way, near in shape to a deformation whose r points the opposite
  # way, and the line between the two twisted the cable a full turn (66 of 170 edges at 50
  # samples ended on another equilibrium; 23 with ±1.8).
  rx: [-1.8, 1.8]
  ry: [-1.8, 1.8]
  rz: [-1.8, 1.8]
