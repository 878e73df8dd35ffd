# The benchmark scene (paper §4): the default scene; the eight initial states exp*.ply beside it
# are made by scripts/make_benchmark_suite.sh (drops and seeds recorded there).
cloth:
  size: [0.5, 0.5]          # m
  resolution: [40, 40]      # nodes
  mass: 0.1                 # kg
  thickness: 0.002          # m
  material: cotton          # preset: silk, cotton_shirting, cotton, denim, knit (docs/scenes.md)
  stretch_stiffness: 2000   # N/m, in-plane tensile stiffness (overrides the preset)
  shear_stiffness: 30       # N/m, in-plane shear stiffness
  bending_rigidity: 6.0e-5  # N*m, flexural rigidity G: bending length (G/w)^(1/3) = 25 mm
  internal_damping: 0.02    # s, Rayleigh beta: internal damping force -beta K v
  air_drag: 1.2             # drag coefficient of the sheet moving along its normal
  bend: 0.05                # Bullet only: kLST of distance-2 links (solver aid, not the bending)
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
  settle_rule: means        # means (window means, issue 13) | pairs (before)
  settle_max_time: 2.0      # s
  seed: 1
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
  pull_min: 0.04            # m, drag distance at force_min
  pull_max: 0.24            # m, drag distance at force_max
  max_iterations: 40
  halt_global_flatness: null
