description: "P01-P10: paired three-waypoint tasks for the simulation-real comparison (built by tests/planning/make_reference_tasks.cc; do not edit by hand)"
tasks:
  - name: P01
    mode: approach
    initial_tip_m: [-0.1913035914, -1.31303957, 0.0826024293]
    initial_pitch_deg: -15.0100589
    initial_joints_rad: [0.8742859681, 2.424033362, 4.103655618, -1.670464704]
    waypoints_m:
      - [-0.1913035914, -1.31303957, 0.0826024293]
      - [1.004037989, -0.7498062637, -0.05869878535]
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
    initial_tip_m: [-0.1913035914, -1.31303957, 0.0826024293]
    initial_pitch_deg: -15.0100589
    initial_joints_rad: [0.8742859681, 2.424033362, 4.103655618, -1.670464704]
    waypoints_m:
      - [-0.1913035914, -1.31303957, 0.0826024293]
      - [0.7522707565, -0.9373588066, -0.05869878535]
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
    initial_tip_m: [-0.1913035914, -1.31303957, 0.0826024293]
    initial_pitch_deg: -15.0100589
    initial_joints_rad: [0.8742859681, 2.424033362, 4.103655618, -1.670464704]
    waypoints_m:
      - [-0.1913035914, -1.31303957, 0.0826024293]
      - [0.5657992398, -1.154030255, -0.05869878535]
      - [1.1, -0.6, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P06
    mode: transport
    initial_tip_m: [1.099819229, 0.5499143439, -0.3000044607]
    initial_pitch_deg: 46.75495227
    initial_joints_rad: [0.7043093474, 2.424033362, 3.195629432, 0.4427447689]
    waypoints_m:
      - [1.099819229, 0.5499143439, -0.3000044607]
      - [1.004036381, -0.7498053119, 0.08264089405]
      - [-0.1913234741, -1.313234874, 0.08264089405]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P07
    mode: transport
    initial_tip_m: [1.099804288, 0.2499588745, -0.350005411]
    initial_pitch_deg: 78.49769684
    initial_joints_rad: [0.7045796024, 2.424033362, 2.64134377, 0.212271364]
    waypoints_m:
      - [1.099804288, 0.2499588745, -0.350005411]
      - [0.8745393682, -0.8348168167, 0.08264089405]
      - [-0.1913234741, -1.313234874, 0.08264089405]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P08
    mode: transport
    initial_tip_m: [1.099800168, -0.0499902767, -0.3999974395]
    initial_pitch_deg: 85.92612097
    initial_joints_rad: [0.6622001465, 2.424033362, 2.554072767, -0.04307582875]
    waypoints_m:
      - [1.099800168, -0.0499902767, -0.3999974395]
      - [0.7522698511, -0.9373571089, 0.08264089405]
      - [-0.1913234741, -1.313234874, 0.08264089405]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P09
    mode: transport
    initial_tip_m: [1.099808237, -0.3499435511, -0.3200087121]
    initial_pitch_deg: 70.82762927
    initial_joints_rad: [0.7254884785, 2.424033362, 2.754302827, -0.2930389356]
    waypoints_m:
      - [1.099808237, -0.3499435511, -0.3200087121]
      - [0.643135379, -1.052326138, 0.08264089405]
      - [-0.1913234741, -1.313234874, 0.08264089405]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P10
    mode: transport
    initial_tip_m: [1.099822853, -0.599908377, -0.3799849705]
    initial_pitch_deg: 35.87749489
    initial_joints_rad: [0.6053570445, 2.424033362, 3.48442918, -0.4773453856]
    waypoints_m:
      - [1.099822853, -0.599908377, -0.3799849705]
      - [0.5657983396, -1.154028965, 0.08264089405]
      - [-0.1913234741, -1.313234874, 0.08264089405]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
