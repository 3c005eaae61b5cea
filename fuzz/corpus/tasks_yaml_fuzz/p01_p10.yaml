description: "P01-P10: paired three-waypoint tasks for the simulation-real comparison (built by tests/planning/make_reference_tasks.cc; do not edit by hand)"
tasks:
  - name: P01
    mode: approach
    initial_tip_m: [-0.1999795651, -0.8998562062, 0.0998624167]
    initial_pitch_deg: 104.24058
    initial_joints_rad: [1.27946991, 2.008549414, 2.03263934, -1.7251172]
    waypoints_m:
      - [-0.1999795651, -0.8998562062, 0.0998624167]
      - [0.8193064368, -0.656304891, -0.05006879165]
      - [1.1, 0.55, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P02
    mode: approach
    initial_tip_m: [0.7458821452, 0, -0.4114903361]
    initial_pitch_deg: 111.1538123
    initial_joints_rad: [0.9, 1.3, 3, 0]
    waypoints_m:
      - [0.7458821452, 0, -0.4114903361]
      - [0.9306520161, 0.1055396858, -0.3057451681]
      - [1.1, 0.25, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P03
    mode: approach
    initial_tip_m: [-0.1999795651, -0.8998562062, 0.0998624167]
    initial_pitch_deg: 104.24058
    initial_joints_rad: [1.27946991, 2.008549414, 2.03263934, -1.7251172]
    waypoints_m:
      - [-0.1999795651, -0.8998562062, 0.0998624167]
      - [0.5967342126, -0.8010886691, -0.05006879165]
      - [1.1, -0.05, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P04
    mode: approach
    initial_tip_m: [0.6204213301, -0.6804213301, -0.484996973]
    initial_pitch_deg: 82.5059225
    initial_joints_rad: [0.8, 1.5, 3.4, -0.7853981634]
    waypoints_m:
      - [0.6204213301, -0.6804213301, -0.484996973]
      - [0.8727286918, -0.558114186, -0.3424984865]
      - [1.1, -0.35, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P05
    mode: approach
    initial_tip_m: [-0.1999795651, -0.8998562062, 0.0998624167]
    initial_pitch_deg: 104.24058
    initial_joints_rad: [1.27946991, 2.008549414, 2.03263934, -1.7251172]
    waypoints_m:
      - [-0.1999795651, -0.8998562062, 0.0998624167]
      - [0.4415186829, -0.9883722544, -0.05006879165]
      - [1.1, -0.6, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P06
    mode: transport
    initial_tip_m: [1.099819406, 0.5499143593, -0.3000082609]
    initial_pitch_deg: 57.4366559
    initial_joints_rad: [0.6120037987, 2.791917718, 2.733619727, 0.4427447204]
    waypoints_m:
      - [1.099819406, 0.5499143593, -0.3000082609]
      - [0.8192852259, -0.6562876305, 0.1]
      - [-0.2, -0.9, 0.1]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P07
    mode: transport
    initial_tip_m: [1.099804745, 0.2499565018, -0.3500048347]
    initial_pitch_deg: 87.17901462
    initial_joints_rad: [0.5953133211, 2.791917718, 2.231208117, 0.2122693279]
    waypoints_m:
      - [1.099804745, 0.2499565018, -0.3500048347]
      - [0.7026632578, -0.7196993673, 0.1]
      - [-0.2, -0.9, 0.1]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P08
    mode: transport
    initial_tip_m: [1.099800168, -0.04999084896, -0.3999956223]
    initial_pitch_deg: 94.56490357
    initial_joints_rad: [0.5506032902, 2.791917718, 2.147010068, -0.04307632126]
    waypoints_m:
      - [1.099800168, -0.04999084896, -0.3999956223]
      - [0.5967178622, -0.8010666333, 0.1]
      - [-0.2, -0.9, 0.1]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P09
    mode: transport
    initial_tip_m: [1.099808779, -0.3499420324, -0.3200104158]
    initial_pitch_deg: 79.66002484
    initial_joints_rad: [0.6192793637, 2.791917718, 2.338473203, -0.2930376063]
    waypoints_m:
      - [1.099808779, -0.3499420324, -0.3200104158]
      - [0.5052073086, -0.8980836777, 0.1]
      - [-0.2, -0.9, 0.1]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P10
    mode: transport
    initial_tip_m: [1.099822387, -0.599908363, -0.3799899313]
    initial_pitch_deg: 49.52658893
    initial_joints_rad: [0.5264399798, 2.791917718, 2.957240258, -0.47734554]
    waypoints_m:
      - [1.099822387, -0.599908363, -0.3799899313]
      - [0.4415072809, -0.9883474081, 0.1]
      - [-0.2, -0.9, 0.1]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
