# Friction of the anisotropic friction skin (AFS) on six surfaces.
# Source: Saab et al., "Design of a miniature modular inchworm robot with an
# anisotropic friction skin", Table I (Section 7.1): 10 trials per surface,
# every value given as [mean, standard deviation].
#
# Directions are in the module's own frame: F forward (sliding the way the
# robot travels), B backward, T transverse (sideways).
#   static:      static friction coefficients mu (dimensionless), from the
#                tilted-plane method.
#   intercept:   intercept b of the linear fit of the pulling force
#                F/(m g) = slope * v + b at constant pulling speed
#                (dimensionless); the paper's "dynamic" coefficient.
#   slope:       slope of that fit. The paper prints it in 1e-3 N s/mm,
#                which is numerically the same as N s/m; stored here in N s/m.
#
# The base model uses the static coefficients only (see docs/model.md for the
# evidence); intercept and slope feed the optional friction effects.
format: mmir-surfaces-v1
surfaces:
  anodized_aluminum:
    description: Anodized aluminium plate (smoothest surface)
    static: {F: [0.43, 0.02], T: [0.44, 0.01], B: [0.44, 0.01]}
    intercept: {F: [0.04, 0.8], T: [0.06, 0.03], B: [0.09, 0.03]}
    slope_N_s_per_m: {F: [1.4, 0.8], T: [5.3, 0.8], B: [6.6, 0.9]}
  floor_tiles:
    description: Vinyl floor tiles
    static: {F: [0.44, 0.02], T: [0.51, 0.02], B: [0.57, 0.02]}
    intercept: {F: [0.34, 0.03], T: [0.50, 0.03], B: [0.54, 0.04]}
    slope_N_s_per_m: {F: [0.8, 1.0], T: [0.0, 1.0], B: [0.2, 1.0]}
  polished_wood:
    description: Polished wood
    static: {F: [0.44, 0.02], T: [0.47, 0.02], B: [0.68, 0.04]}
    intercept: {F: [0.32, 0.04], T: [0.46, 0.05], B: [0.46, 0.06]}
    slope_N_s_per_m: {F: [1.2, 1.1], T: [1.2, 1.0], B: [1.9, 1.8]}
  carpet:
    description: Carpet
    static: {F: [0.51, 0.02], T: [0.97, 0.04], B: [1.46, 0.08]}
    intercept: {F: [0.17, 0.04], T: [0.58, 0.06], B: [0.67, 0.05]}
    slope_N_s_per_m: {F: [4.3, 0.1], T: [0.70, 1.1], B: [0.6, 1.4]}
  composite_wood:
    description: Composite wood
    static: {F: [0.43, 0.01], T: [0.99, 0.03], B: [1.42, 0.12]}
    intercept: {F: [0.33, 0.03], T: [0.61, 0.04], B: [0.77, 0.08]}
    slope_N_s_per_m: {F: [0.9, 0.9], T: [0.61, 0.9], B: [1.5, 1.0]}
  concrete_brick:
    description: Concrete brick
    static: {F: [0.67, 0.03], T: [1.13, 0.11], B: [1.52, 0.12]}
    intercept: {F: [0.42, 0.04], T: [0.46, 0.05], B: [0.93, 0.07]}
    slope_N_s_per_m: {F: [0.7, 1.0], T: [1.30, 1.0], B: [0.7, 1.6]}
