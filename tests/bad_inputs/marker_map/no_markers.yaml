keypoint_set: arm_hand_28
