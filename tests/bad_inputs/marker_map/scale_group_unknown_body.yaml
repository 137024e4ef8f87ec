# Marker map of models/arm_hand_right.xml (see docs/model.md).
# markers: keypoint name (of the keypoint set) -> site name in the MJCF.
# scale_groups: group name -> bodies whose child-body offsets and sites the group's isotropic
# scale multiplies (paper, section on model scaling: humerus, ulna, radius, hand including
# the metacarpals, and an overall scale that captures finger length: here "fingers").
keypoint_set: arm_hand_28
markers:
  sternum: sternum
  clavicle: clavicle
  shoulder: shoulder
  elbow_lateral: elbow_lateral
  elbow_medial: elbow_medial
  wrist_radial: wrist_radial
  wrist_ulnar: wrist_ulnar
  wrist: wrist
  thumb_cmc: thumb_cmc
  thumb_mcp: thumb_mcp
  thumb_ip: thumb_ip
  thumb_tip: thumb_tip
  index_mcp: index_mcp
  index_pip: index_pip
  index_dip: index_dip
  index_tip: index_tip
  middle_mcp: middle_mcp
  middle_pip: middle_pip
  middle_dip: middle_dip
  middle_tip: middle_tip
  ring_mcp: ring_mcp
  ring_pip: ring_pip
  ring_dip: ring_dip
  ring_tip: ring_tip
  little_mcp: little_mcp
  little_pip: little_pip
  little_dip: little_dip
  little_tip: little_tip
scale_groups:
  humerus: [humerus]
  ulna: [ulna]
  radius: [radius]
  hand: [carpus, hand, thumb_metacarpal, ring_metacarpal, little_metacarpal]
  fingers: [thumb_proximal, thumb_distal, index_proximal, index_middle, index_distal,
            middle_proximal, middle_middle, middle_distal, ring_proximal, ring_middle,
            ring_distal, little_proximal, little_middle, little_distal]
