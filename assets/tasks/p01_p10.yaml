description: "P01-P10: paired three-waypoint tasks for the simulation-real comparison (built by tests/planning/make_reference_tasks.cc; do not edit by hand)"
tasks:
  - name: P01
    mode: approach
    initial_tip_m: [-0.1923704469, -1.323704298, 0.08473614002]
    initial_pitch_deg: -15.0105866
    initial_joints_rad: [0.8455135214, 2.52, 4.036470637, -1.670464992]
    waypoints_m:
      - [-0.1923704469, -1.323704298, 0.08473614002]
      - [1.008418473, -0.7528933341, -0.05763192999]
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
    initial_tip_m: [-0.1923704469, -1.323704298, 0.08473614002]
    initial_pitch_deg: -15.0105866
    initial_joints_rad: [0.8455135214, 2.52, 4.036470637, -1.670464992]
    waypoints_m:
      - [-0.1923704469, -1.323704298, 0.08473614002]
      - [0.7557801155, -0.9414088741, -0.05763192999]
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
    initial_tip_m: [-0.1923704469, -1.323704298, 0.08473614002]
    initial_pitch_deg: -15.0105866
    initial_joints_rad: [0.8455135214, 2.52, 4.036470637, -1.670464992]
    waypoints_m:
      - [-0.1923704469, -1.323704298, 0.08473614002]
      - [0.5683536712, -1.158741256, -0.05763192999]
      - [1.1, -0.6, -0.2]
    target_pitch_deg: 70
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P06
    mode: transport
    initial_tip_m: [1.099819145, 0.5499147211, -0.3000068394]
    initial_pitch_deg: 50.82102178
    initial_joints_rad: [0.6837173653, 2.52, 3.049288475, 0.4427450624]
    waypoints_m:
      - [1.099819145, 0.5499147211, -0.3000068394]
      - [1.008417146, -0.7528921246, 0.08477459952]
      - [-0.1923899733, -1.323899714, 0.08477459952]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P07
    mode: transport
    initial_tip_m: [1.099804922, 0.2499558971, -0.3500055353]
    initial_pitch_deg: 81.66377696
    initial_joints_rad: [0.6772630725, 2.52, 2.51743514, 0.2122687982]
    waypoints_m:
      - [1.099804922, 0.2499558971, -0.3500055353]
      - [0.8785349132, -0.8383881808, 0.08477459952]
      - [-0.1923899733, -1.323899714, 0.08477459952]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P08
    mode: transport
    initial_tip_m: [1.099800195, -0.04998999828, -0.3999965967]
    initial_pitch_deg: 89.06330421
    initial_joints_rad: [0.6340159278, 2.52, 2.431536171, -0.04307558815]
    waypoints_m:
      - [1.099800195, -0.04998999828, -0.3999965967]
      - [0.7557794848, -0.9414069983, 0.08477459952]
      - [-0.1923899733, -1.323899714, 0.08477459952]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P09
    mode: transport
    initial_tip_m: [1.099808772, -0.3499418476, -0.3200091731]
    initial_pitch_deg: 74.06805391
    initial_joints_rad: [0.6993283787, 2.52, 2.62794021, -0.2930374619]
    waypoints_m:
      - [1.099808772, -0.3499418476, -0.3200091731]
      - [0.6461134482, -1.056781502, 0.08477459952]
      - [-0.1923899733, -1.323899714, 0.08477459952]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
  - name: P10
    mode: transport
    initial_tip_m: [1.099822489, -0.5999086898, -0.3799864765]
    initial_pitch_deg: 41.37765209
    initial_joints_rad: [0.5908663709, 2.52, 3.306957363, -0.4773457264]
    waypoints_m:
      - [1.099822489, -0.5999086898, -0.3799864765]
      - [0.5683527087, -1.158739941, 0.08477459952]
      - [-0.1923899733, -1.323899714, 0.08477459952]
    target_pitch_deg: 180
    intermediate_tolerance_m: 0.4
    endpoint_tolerance_m: 0.25
