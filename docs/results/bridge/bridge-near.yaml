name: bridge-near
seed: 1
spawn_order: name
anchor_positions:
- - -1.28
  - -1.01
- - -0.89
  - -0.75
max_bond: 4
anchor_schedule:
- t: 200.0
  anchor: 1
  position:
  - -0.45
  - -0.45
- t: 300.0
  anchor: 0
  position:
  - -1.0
  - 0.1
- t: 400.0
  anchor: 1
  position:
  - -0.2
  - 0.3
species:
- name: o_like
  mass: 22.4
  charge: 6.0
  count: 13
  bound: 2
  orbitals:
  - 2
  - 1
  - 0
  radius: 0.05
  anchor: false
  symbol: O
  kinematics: null
- name: c_like
  mass: 16.799999999999997
  charge: 7.8
  count: 5
  bound: 2
  orbitals:
  - 2
  - 0
  - 1
  radius: 0.05
  anchor: false
  symbol: C
  kinematics: null
- name: anchor
  mass: 200.0
  charge: 40.0
  count: 2
  bound: 1
  orbitals:
  - 1
  - 1
  - 0
  radius: 0.06
  anchor: true
  symbol: X
  kinematics: null
world:
  half_width: 1.95
  sensing: 0.5
  safezone: 0.15
  v_max: 0.12
  dt: 0.01
  init_spread: 0.8717948717948718
  init_velocity_spread: 0.0
  dim: 2
  arena: polygon
  walls: []
  n_rays: 32
  ray_step: 0.2
  ray_range: null
  wall_cutoff: null
  line_of_sight: true
  kinematics: unicycle-gazebo
controller:
  mh_iterations: 100
  burn_in: 0.6
  proposal_sigma: 0.03
  temperature: 1.0
  epsilon: 0.04
  epsilon0: 0.04
  r0: 0.8
  alpha: 1.0
  pair_scale: 1.44
  wall_scale: 0.5
  wall_radius_factor: 0.8
  wall_step: 0.1
  wall_charge: 16.0
  nonbonded_strength: -0.01
  hydrogen_strength: 7.0
  hydrogen_type: null
  bonded_factor: 1.6666666666666667
  out_of_range_penalty: 10000.0
  pair_scale_bonded: 1.008
  pair_scale_anchor: 0.864
  phi_scale: 0.8
  anchor_penalty: 100000000.0
  anchor_bonded_factor: 1.0
  velocity_bound: linf
  precedence: index
  kinetic: band
  interaction: code
  precision: float32
