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
  rx: [-3.1415927, 3.1415927]   # rad, rotation vector of the second end
  ry: [-3.1415927, 3.1415927]
  rz: [-3.1415927, 3.1415927]
