# Generator map of MyoSuite's MyoArm (myo_sim/arm/myoarm.xml, MyoHub myo_sim commit
# 2cef885; not in this repository: ../shared/data/myo_sim, see docs/synthetic.md
# "A different model as generator"), for synthetic trials fitted with
# models/arm_hand_right.xml. Every choice below is explained there, with the
# measurements that support it (tests/synthetic/generator_test.cc).
marker_map:
  keypoint_set: arm_hand_28
  markers:
    # Arm: MyoSuite's surface markers where MyoArm has one for our landmark.
    sternum: R.Clavicle_marker        # on the thorax side of the right clavicle's medial end, 7 mm right of MyoArm's midline: the jugular notch region
    clavicle: body:clavphant          # the lateral end of the clavicle (acromioclavicular joint); MyoArm has no mid-clavicle point
    shoulder: body:humerus            # glenohumeral centre
    elbow_lateral: R.Elbow.Lateral_marker
    elbow_medial: R.Elbow.Medial_marker
    wrist_radial: R.Radius_marker
    wrist_ulnar: R.Ulna_marker
    # Hand: joint centres are body origins (the body that the joint moves).
    wrist: body:lunate                # radiocarpal joint (deviation, flexion)
    thumb_cmc: body:firstmc
    thumb_mcp: body:proximal_thumb
    thumb_ip: body:distal_thumb
    thumb_tip: THtip
    index_mcp: body:proxph2
    index_pip: body:midph2
    index_dip: body:distph2
    index_tip: IFtip
    middle_mcp: body:proxph3
    middle_pip: body:midph3
    middle_dip: body:distph3
    middle_tip: MFtip
    ring_mcp: body:proxph4
    ring_pip: body:midph4
    ring_dip: body:distph4
    ring_tip: RFtip
    little_mcp: body:proxph5
    little_pip: body:midph5
    little_dip: body:distph5
    little_tip: LFtip
  # The fit model's groups on MyoArm's bodies: a group scales its bodies'
  # child offsets and sites, as in models/arm_hand_right.map.yaml.
  scale_groups:
    humerus: [humerus]
    ulna: [ulna]
    radius: [radius]
    hand: [lunate, scaphoid, pisiform, triquetrum, capitate, trapezium, trapezoid, hamate,
           firstmc, secondmc, thirdmc, fourthmc, fifthmc]
    fingers: [proximal_thumb, distal_thumb, proxph2, midph2, distph2, proxph3, midph3, distph3,
              proxph4, midph4, distph4, proxph5, midph5, distph5]
# The motion library's coordinates (models/arm_hand_right.xml names) -> MyoArm joints.
# MyoArm joint = offset_deg + sign * scale * coordinate, clamped into MyoArm's range.
coordinates:
  # MoBL's shoulder: plane of elevation, elevation, minus the plane (the coupled
  # shoulder1_r2), then axial rotation; ours: plane, elevation, rotation. Ours
  # equals MoBL's with shoulder_rot = shoulder_rotation + shoulder_elevation_plane.
  shoulder_elevation_plane: {joint: elv_angle, sign: 1, also: [{joint: shoulder_rot, sign: 1}]}
  shoulder_elevation: {joint: shoulder_elv, sign: 1}
  shoulder_rotation: {joint: shoulder_rot, sign: 1}
  elbow_flexion: {joint: elbow_flexion, sign: 1}
  pronation: {joint: pro_sup, sign: 1}
  wrist_deviation: {joint: deviation, sign: -1}        # ours: ulnar positive
  wrist_flexion: {joint: flexion, sign: 1}
  thumb_cmc_flexion: {joint: cmc_flexion, sign: 1}
  thumb_cmc_abduction: {joint: cmc_abduction, sign: -1}
  thumb_mcp_flexion: {joint: mp_flexion, sign: -1}    # MyoArm's thumb flexes negative
  thumb_mcp_abduction: none           # MyoArm's thumb MCP is a single flexion hinge
  thumb_ip_flexion: {joint: ip_flexion, sign: -1}
  index_mcp_abduction: {joint: mcp2_abduction, sign: 1}
  index_mcp_flexion: {joint: mcp2_flexion, sign: 1}
  index_pip_flexion: {joint: pm2_flexion, sign: 1}
  index_dip_flexion: {joint: md2_flexion, sign: 1}
  middle_mcp_abduction: {joint: mcp3_abduction, sign: 1}
  middle_mcp_flexion: {joint: mcp3_flexion, sign: 1}
  middle_pip_flexion: {joint: pm3_flexion, sign: 1}
  middle_dip_flexion: {joint: md3_flexion, sign: 1}
  ring_mcp_abduction: {joint: mcp4_abduction, sign: -1}   # ours: away from the middle finger
  ring_mcp_flexion: {joint: mcp4_flexion, sign: 1}
  ring_pip_flexion: {joint: pm4_flexion, sign: 1}
  ring_dip_flexion: {joint: md4_flexion, sign: 1}
  little_mcp_abduction: {joint: mcp5_abduction, sign: -1}
  little_mcp_flexion: {joint: mcp5_flexion, sign: 1}
  little_pip_flexion: {joint: pm5_flexion, sign: 1}
  little_dip_flexion: {joint: md5_flexion, sign: 1}
base:
  body: thorax                        # OpenSim's thorax frame: x anterior, y superior, z right
  axes_in_root:                       # in ours: x anterior, y left, z up
    x: [1, 0, 0]
    y: [0, 0, 1]
    z: [0, -1, 0]
  align: [sternum]                    # the jugular notch landmarks coincide (the thorax origin's level)
# MyoArm's skin: the capsules and ellipsoids of classes myohand_coll and
# myoarm_coll (group 4); its bones are meshes (group 0) and its wrapping
# surfaces group 3.
occlusion_geom_groups: [4]
