# The 21 keypoints of Pose2Sim's BODY_25B skeleton, in the order of its TRC
# files (Pose2Sim leaves out the eyes and ears and adds CHip, which it
# computes rather than detects). Names as in the precomputed detector's
# body_25b layout (detectors/precomputed.cc): Neck is OpenPose's UpperNeck,
# Head its HeadTop. Used by experiments/configs/pose2sim_demo.yaml.
name: pose2sim_body_25b
keypoints: [RHip, RKnee, RAnkle, RBigToe, RSmallToe, RHeel, LHip, LKnee, LAnkle, LBigToe,
            LSmallToe, LHeel, Neck, Head, Nose, RShoulder, RElbow, RWrist, LShoulder, LElbow,
            LWrist]
edges: [[RHip, RKnee], [RKnee, RAnkle], [RAnkle, RBigToe], [RBigToe, RSmallToe], [RAnkle, RHeel],
        [LHip, LKnee], [LKnee, LAnkle], [LAnkle, LBigToe], [LBigToe, LSmallToe], [LAnkle, LHeel],
        [RHip, LHip], [Neck, Head], [Head, Nose], [Neck, RShoulder], [RShoulder, RElbow],
        [RElbow, RWrist], [Neck, LShoulder], [LShoulder, LElbow], [LElbow, LWrist],
        [RShoulder, RHip], [LShoulder, LHip]]
