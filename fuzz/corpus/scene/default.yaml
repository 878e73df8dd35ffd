# The default clothloop scene (embedded in the program; `clothloop run` uses it).
# Every key is optional; see docs/scenes.md for units and ranges.
cloth:
  size: [0.5, 0.5]          # m
  resolution: [40, 40]      # nodes
  mass: 0.1                 # kg
  thickness: 0.002          # m
  stretch: 1.0              # structural stiffness (0, 1]
  shear: 0.9                # shear stiffness [0, 1]
  bend: 0.05                # bending stiffness [0, 1]
  damping: 1.0              # 1/s
  friction: 0.5             # cloth-cloth mu
  self_collision: true
table:
  size: [1.2, 1.2]          # m
  friction: 0.8             # cloth-table mu
  tilt_deg: 0
sim:
  backend: bullet
  contact: coulomb
  timestep: 0.0020833333333333333
  solver_iterations: 15
  settle_speed: 0.005       # m/s
  settle_window: 0.1        # s
  settle_max_time: 2.0      # s
  seed: 1
massspring:                 # the paper's mass-spring simulator (sim.backend: massspring)
  structural_stiffness: 300 # N/m per structural spring
  shear_stiffness: 30       # N/m per shear spring (0 = none)
  bending_stiffness: 1.0    # N/m per bending spring (0 = none)
  structural_limit: 0.1     # band: |l - l0| <= limit * l0 after every step (Provot)
  shear_limit: 0.3          # fraction of the rest length
  bending_limit: 1.0        # 1 = a fold may bring the ends of a bending spring together
  limit_iterations: 20      # strain-limiting passes per step (0 = no band)
  contact_passes: 2         # band-then-contact passes per step (1 = like the Bullet backend)
  integrator: implicit      # implicit (Baraff-Witkin, CG) | explicit (symplectic Euler)
  substeps: 0               # explicit only; 0 = from the stability bound
  cg_iterations: 200        # implicit only: most CG iterations per step
  cg_tolerance: 0.0001      # implicit only: relative residual that ends the solve
gripper:
  radius: 0.02              # m
  speed: 0.5                # m/s
  force_duration: 0.5       # s
  lift_height: 0.05         # m
camera:
  distance: 1.0             # m above the table
  width: 640
  height: 480
  fx: 525
  fy: 525
  noise: none
  depth_source: mesh        # mesh (OSMesa) | points (the paper's point path)
crumple:
  drops: 3
  lift_height: [0.2, 0.4]   # m
  lateral: 0.1              # m
planner:
  method: geometry
  mode: drag                # drag (kinematic pull) | force (the paper's pushed nodes)
  force_min: 0.5            # N
  force_max: 3.0            # N
  score_for_max: 2000       # wrinkle score that earns force_max
  pull_min: 0.02            # m, drag distance at force_min
  pull_max: 0.12            # m, drag distance at force_max
  max_iterations: 40
  halt_global_flatness: null
